"""Simulate the Fig. 3 problem at the paper's lambda_0, in one line (``python -m slipplan.app.demo``).

``make install`` runs it once, so that numba compiles the kernels into their on-disk cache.
"""

from __future__ import annotations

from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.simulation.simulate import simulate


def main() -> None:
    spec = to_run_spec(compose_run(["experiment=fig3"]))
    p = spec.problem
    res = simulate(p.model, p.basis, p.lambda0, p.x0, n_output=spec.n_output)
    status = getattr(res.status, "name", res.status)
    print(
        f"slipplan: numba kernels compiled and cached (Fig. 3 at lambda_0 on {spec.surface}: {status}, "
        f"{res.n_steps} steps, {len(res.switches)} switches)"
    )


if __name__ == "__main__":
    main()
