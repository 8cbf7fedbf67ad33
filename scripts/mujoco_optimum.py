"""Does a motion in a plan's basis reach the target in MuJoCo? ``python scripts/mujoco_optimum.py fig5``.

Gauss-Newton on the plan's coefficients lambda, each run driven open loop in MuJoCo at the plan's
own surface's mu: the torques held over the tracking grid (``tracking.sample_period``, the
reference's hold offset added, clipped to ``robot.torque_limit``), a step halved until
|y(T) - y_d| falls.  The Jacobian of y(T):

- by default, forward differences of MuJoCo runs (n_lambda + 1 runs an iteration): what is
  reachable in MuJoCo;
- with ``--trials``, slipplan's nominal model's (forward differences on it), then Broyden's update
  from each MuJoCo run, one MuJoCo run an iteration and each step taken whole: learning across
  trials, each trial driven open loop and its terminal error the only measurement.

Run it after ``make reproduce`` (it reads the stored plan); it prints |y(T) - y_d| and the position
error of the plan and of each iteration.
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
from slipplan.tracking.plant import as_plant
from slipplan.tracking.reference import hold_offset, sample_plan


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", help="a paper experiment (fig5, table3_2a, ...) or a stored run directory")
    parser.add_argument("--iterations", type=int, default=12)
    parser.add_argument("--trials", action="store_true", help="the model's Jacobian and Broyden's update")
    parser.add_argument("--step", type=float, default=1e-3, help="the finite-difference step on lambda")
    parser.add_argument("--tol", type=float, default=1e-3, help="stop once |y(T) - y_d| is below it")
    args = parser.parse_args()

    spec, lam, _ = load_plan(find_plan(args.plan))
    problem, options = spec.problem, TrackingOptions()
    reference = sample_plan(limited_problem(problem, options), lam, options.sample_period, options.hold)
    rows, offset = problem.basis.mean_rows(reference.t[:-1], reference.t[1:]), hold_offset(reference)
    mujoco, limit = MujocoPlant(problem.model, MujocoOptions()), problem.model.robot.torque_limit
    shape, p = (problem.basis.n_inputs, problem.basis.n_per_input), problem.model.pack()

    def miss(coefficients: np.ndarray, plant=mujoco) -> np.ndarray:
        """y(T) - y_d on ``plant`` under the held torques of ``coefficients`` (NaN: the plant failed)."""
        torques = np.clip(rows @ coefficients.reshape(shape).T + offset, -limit, limit)
        plant.start(problem.x0)
        for u in torques:
            step = plant.step(u, options.sample_period)
            if not step.success:
                return np.full(3, np.nan)
        return output(step.x, p) - problem.target

    def differences(plant, at: np.ndarray, e: np.ndarray, h: float) -> np.ndarray:
        return np.column_stack([(miss(at + h * np.eye(at.size)[i], plant) - e) / h for i in range(at.size)])

    def report(label: str, e: np.ndarray) -> None:
        print(f"{args.plan} {label}: |y(T) - y_d| {np.linalg.norm(e):.5f}, position {np.hypot(*e[:2]):.5f} m")

    e = miss(lam)
    report("the plan", e)
    if args.trials:
        nominal = as_plant(problem.model, reference.options)
        jacobian = differences(nominal, lam, miss(lam, nominal), 1e-5)
    for iteration in range(1, args.iterations + 1):
        if not args.trials:
            jacobian = differences(mujoco, lam, e, args.step)
        step = -np.linalg.lstsq(jacobian, e, rcond=None)[0]
        for share in (1.0,) if args.trials else (1.0, 0.5, 0.25, 0.125):
            trial = miss(lam + share * step)
            if args.trials or np.linalg.norm(trial) < np.linalg.norm(e):
                break
        else:
            report(f"no step reduces it at iteration {iteration}, it stays", e)
            return
        if args.trials:  # Broyden: the Jacobian made to map this step onto the change it made
            jacobian = jacobian + np.outer(trial - e - jacobian @ step, step) / (step @ step)
        lam, e = lam + share * step, trial
        report(f"{'trial' if args.trials else 'iteration'} {iteration + int(args.trials)}", e)
        if np.linalg.norm(e) < args.tol:
            return


if __name__ == "__main__":
    main()
