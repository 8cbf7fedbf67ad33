"""The integrator's tolerances and budgets (config keys ``planner.rtol`` ... ``planner.fallback``)."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from slipplan.simulation.integrators import METHODS as BACKENDS
from slipplan.validation import LIMITS, InvalidValue, check

METHODS = tuple(BACKENDS)
#: The sensitivity columns J and the slip task's gradient start at exactly 0; an absolute
#: tolerance of atol on them kept LSODA in its Adams mode for 200,000 steps inside the
#: start-up transient (the reproducer in tests/test_failure_semantics.py).  They are held to rtol and
#: this multiple of atol.
SENSITIVITY_ATOL_RATIO = 100.0


@dataclass(frozen=True)
class IntegratorOptions:
    """Tolerances and budgets of the integrator; each field is the config key ``planner.<field>``.

    ``rtol`` applies to every component of the augmented state, ``atol`` to the
    state and the integrals and ``SENSITIVITY_ATOL_RATIO * atol`` to the
    sensitivities.  ``max_steps`` bounds the steps of one integration and
    ``max_simulation_s`` its wall-clock time (None: no time budget); ``integrator`` is the
    backend (:data:`slipplan.simulation.integrators.METHODS`) and ``fallback`` is tried when it
    fails (None: no fallback).
    """

    integrator: str = "BDF"
    rtol: float = 1e-8
    atol: float = 1e-10
    max_steps: int = 200_000
    max_simulation_s: float | None = None
    fallback: str | None = "Radau"

    def tightened(self, factor: float) -> IntegratorOptions:
        """These options with rtol (at least its lower limit) and atol times ``factor``.

        A backend whose ``TIGHTENS_ATOL`` is false keeps its atol."""
        backend = BACKENDS[self.integrator]
        atol = self.atol * factor if backend.TIGHTENS_ATOL else self.atol
        return dataclasses.replace(self, rtol=max(self.rtol * factor, LIMITS["planner.rtol"].lo), atol=atol)

    def __post_init__(self) -> None:
        check("planner.rtol", self.rtol)
        check("planner.atol", self.atol)
        check("planner.max_steps", self.max_steps)
        if self.max_simulation_s is not None:
            check("planner.max_simulation_s", self.max_simulation_s)
        if self.integrator not in METHODS:
            raise InvalidValue(f"planner.integrator: must be one of {METHODS}, got {self.integrator!r}")
        if self.fallback not in (None, *METHODS):
            raise InvalidValue(f"planner.fallback: must be one of {METHODS} or null, got {self.fallback!r}")
