"""One BLAS thread for the numerical work whose last bits must not depend on the machine.

OpenBLAS splits a matrix product or factorisation above a size threshold between threads, and the
rounding with it; an optimizer that reads those bits (SLSQP's quasi-Newton updates, the Radau LU)
then takes another path.  :func:`one_thread` runs a function on one BLAS thread, so that the same
config gives the same numbers at any thread count: under Snakemake, which sets the thread count of
its jobs, and in a shell, which gets one thread per core.  The kernels OpenBLAS picks by the CPU
round differently too (:func:`kernels`, which every stored file records); nothing here fixes them.
"""

from __future__ import annotations

import functools


@functools.cache
def _libraries():
    """The process's BLAS libraries, found once (threadpoolctl) when first needed."""
    from threadpoolctl import ThreadpoolController

    return ThreadpoolController()


def one_thread(function):
    """``function`` run with every BLAS library of the process limited to one thread."""

    @functools.wraps(function)
    def on_one_thread(*args, **kwargs):
        with _libraries().limit(limits=1, user_api="blas"):
            return function(*args, **kwargs)

    return on_one_thread


def kernels() -> list[dict]:
    """Each BLAS library of the process: its ``internal_api``, ``version`` and ``architecture`` (the
    kernels OpenBLAS chose for this CPU, or that ``OPENBLAS_CORETYPE`` forced)."""
    from threadpoolctl import threadpool_info  # those loaded now, not when _libraries() was first asked

    fields = ("internal_api", "version", "architecture")
    return [{f: info.get(f) for f in fields} for info in threadpool_info() if info["user_api"] == "blas"]
