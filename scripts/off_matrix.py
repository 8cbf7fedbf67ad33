"""Cells off the mismatch matrix: every stored paper plan on every Table 2 surface with a combined mismatch.

    python scripts/off_matrix.py --mass 0.85 --c1 1.1 --k-s 0.95

Run it after ``make reproduce``.  For each of the twelve paper plans and each of the seven surfaces,
with the mass, c1 and k_s of the true robot off together, it prints the cell's plannability (the
robust planner on the true model, within the torque limit: :mod:`slipplan.analysis.plannable`) and
the end errors of open loop and of the default controller, then a summary line: how many plannable
cells the default controller ends within 2 cm of the target, and on how many cells of any kind it
ends more than 1 cm farther than open loop.  docs/tracking.md quotes it.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from slipplan.analysis.plannable import Memo
from slipplan.app.tracking_store import load_plan
from slipplan.model.dynamics import output
from slipplan.model.surfaces import SURFACES
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.truth import Mismatch, true_model


def end_error(reference, controller_name: str, truth, options: TrackingOptions) -> float:
    module = CONTROLLERS[controller_name]
    loop = closed_loop(reference, module.Controller(reference, module.Settings()), truth, options)
    return float(np.hypot(*(output(loop.x[-1], truth.pack())[:2] - reference.problem.target[:2])))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--mass", type=float, required=True, help="truth.mass_factor")
    parser.add_argument("--c1", type=float, required=True, help="truth.c1_factor")
    parser.add_argument("--k-s", type=float, required=True, help="truth.lateral_attenuation")
    parser.add_argument("--results", default="results", help="where make reproduce wrote its results")
    args = parser.parse_args()
    default, options, memo = next(iter(CONTROLLERS)), TrackingOptions(), Memo()
    summary = pd.read_parquet(Path(args.results) / "summary.parquet")
    rows = []
    for run_id in summary.run_id:
        spec, lam, stored = load_plan(Path(args.results) / "runs" / run_id)
        problem = spec.problem
        reference = sample_plan(problem, lam, options.sample_period, options.hold, tol=spec.options.tol,
                                options=spec.options.simulation)  # fmt: skip
        for surface in SURFACES:
            mismatch = Mismatch(surface=surface, mass_factor=args.mass, c1_factor=args.c1,
                                lateral_attenuation=args.k_s)  # fmt: skip
            truth = true_model(problem.model, mismatch)
            row = {"plan": stored["experiment"], "surface": surface,
                   "plannable": memo.columns(problem, spec.options, mismatch)["plannable"],
                   "open_loop": end_error(reference, "open_loop", truth, options),
                   default: end_error(reference, default, truth, options)}  # fmt: skip
            print(row, flush=True)
            rows.append(row)
    cells = pd.DataFrame(rows)
    plannable = cells[cells.plannable]
    print(
        f"{len(cells)} cells, {len(plannable)} plannable: {default} within 2 cm on "
        f"{int((plannable[default] <= 0.02).sum())} (largest {plannable[default].max():.3g} m); more than "
        f"1 cm farther than open loop on {int((cells[default] > cells.open_loop + 0.01).sum())}"
    )


if __name__ == "__main__":
    main()
