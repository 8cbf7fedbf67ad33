"""Does a motion in a plan's basis reach the target in MuJoCo? ``python scripts/mujoco_optimum.py fig5``.

Gauss-Newton on the plan's coefficients lambda, driven in MuJoCo itself at the plan's own surface's
mu: the torques held over the tracking grid (``tracking.sample_period``, the reference's hold
offset added, clipped to ``robot.torque_limit``), the Jacobian of y(T) by forward differences of
MuJoCo runs, a step halved until |y(T) - y_d| falls.  Run it after ``make reproduce`` (it reads
the stored plan); it prints |y(T) - y_d| and the position error at each iteration.
"""

from __future__ import annotations

import argparse

import numpy as np

from slipplan.app.tracking_store import find_plan, load_plan
from slipplan.model.dynamics import output
from slipplan.tracking.loop import limited_problem
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.mujoco.plant import MujocoPlant
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import hold_offset, sample_plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", help="a paper experiment (fig5, table3_2a, ...) or a stored run directory")
    parser.add_argument("--iterations", type=int, default=12)
    parser.add_argument("--step", type=float, default=1e-3, help="the finite-difference step on lambda")
    parser.add_argument("--tol", type=float, default=1e-3, help="stop once |y(T) - y_d| is below it")
    args = parser.parse_args()

    spec, lam, _ = load_plan(find_plan(args.plan))
    problem, options = spec.problem, TrackingOptions()
    reference = sample_plan(limited_problem(problem, options), lam, options.sample_period, options.hold)
    rows, offset = problem.basis.mean_rows(reference.t[:-1], reference.t[1:]), hold_offset(reference)
    plant, limit = MujocoPlant(problem.model, MujocoOptions()), problem.model.robot.torque_limit
    shape, p = (problem.basis.n_inputs, problem.basis.n_per_input), problem.model.pack()

    def miss(coefficients: np.ndarray) -> np.ndarray:
        """y(T) - y_d in MuJoCo under the held torques of ``coefficients`` (NaN: MuJoCo failed)."""
        torques = np.clip(rows @ coefficients.reshape(shape).T + offset, -limit, limit)
        plant.start(problem.x0)
        for u in torques:
            step = plant.step(u, options.sample_period)
            if not step.success:
                return np.full(3, np.nan)
        return output(step.x, p) - problem.target

    def report(label: str, e: np.ndarray) -> None:
        print(f"{args.plan} {label}: |y(T) - y_d| {np.linalg.norm(e):.5f}, position {np.hypot(*e[:2]):.5f} m")

    e = miss(lam)
    report("the plan", e)
    for iteration in range(1, args.iterations + 1):
        jacobian = np.column_stack(
            [(miss(lam + args.step * np.eye(lam.size)[i]) - e) / args.step for i in range(lam.size)]
        )
        step = -np.linalg.lstsq(jacobian, e, rcond=None)[0]
        for share in (1.0, 0.5, 0.25, 0.125):
            trial = miss(lam + share * step)
            if np.linalg.norm(trial) < np.linalg.norm(e):
                lam, e = lam + share * step, trial
                break
        else:
            report(f"no step reduces it at iteration {iteration}, it stays", e)
            return
        report(f"iteration {iteration}", e)
        if np.linalg.norm(e) < args.tol:
            return


if __name__ == "__main__":
    main()
