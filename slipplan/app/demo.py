"""Simulate the Fig. 3 problem at the paper's lambda_0 and print the result (``python -m slipplan.app.demo``)."""

from __future__ import annotations

import numpy as np

from slipplan.analysis.paper import PAPER_RUNS
from slipplan.model.basis import FourierBasis
from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.simulation.simulate import simulate


def main() -> None:
    run = PAPER_RUNS["fig3"]
    basis = FourierBasis(run.order, run.horizon)
    lam = basis.repeat(run.lambda0_per_wheel)
    model = SlipModel(surface=SURFACES[run.surface])
    res = simulate(model, basis, lam, np.array(run.x0), n_output=401)
    np.set_printoptions(precision=5, suppress=True)
    print(f"Fig. 3 problem at lambda_0 on {run.surface}, T = {run.horizon} s: {res.status} ({res.message})")
    print(f"  x(T) = {res.x_final}")
    print(f"  integrals: {res.integrals}")
    print(f"  {res.n_steps} steps, {len(res.switches)} switches, {res.wall_s * 1e3:.1f} ms")


if __name__ == "__main__":
    main()
