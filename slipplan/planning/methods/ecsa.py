"""ECSA with task priority (Sect. 3, Eqs. 43-47): the paper's method, with fixed decay rates.

    lambda_{k+1} = lambda_k - g0 0J^T 0G^-1 0e - g1 0P 1J^T 1G^-1 1e      (Eq. 47)

with 0J = C(T) J(T) (Eqs. 43, 45), 0G = 0J 0J^T, 0P = I - 0J# 0J, 1G = 1J 1J^T and 1e = 1K;
without a secondary task it is Eq. 46 (:func:`slipplan.planning.steps.ecsa_step`).
"""

from __future__ import annotations

import time

import numpy as np

from slipplan.model.dynamics import output_matrix
from slipplan.planning.constraint import unmet
from slipplan.planning.objectives import SecondaryTask
from slipplan.planning.problem import Status
from slipplan.planning.run import Ending, Point, Run, evaluate, record
from slipplan.planning.stack import rates, stack_step
from slipplan.planning.steps import SINGULAR_COND, ecsa_step, mobility_condition

NEEDS_TASK = False  # runs without a secondary objective (Eq. 46)
#: What to try when the run ends so (only keys this method reads).
ADVICE = {
    Status.max_iterations: "Raise planner.max_iter, or try planner.method=robust.",
    Status.diverged: "Lower planner.decay[0] (gamma0), or try planner.method=robust.",
}
DIVERGENCE_FACTOR = 1e3  # an error this many times the initial one counts as divergence
LAMBDA_GROWTH = 1e3  # |lambda| this many times max(|lambda0|, 1) counts as divergence


def iterate(run: Run, task: SecondaryTask | None) -> Ending:
    """Eqs. 46/47 from ``problem.lambda0`` with the fixed decay rates; returns how the run ended."""
    problem, options = run.problem, run.options
    c = output_matrix(run.p)
    lam = problem.basis.check(problem.lambda0).copy()
    lam_scale = max(float(np.linalg.norm(lam)), 1.0)
    e_first = None
    run.secondary_phase = options.stop_rule == "secondary" and task is not None
    for k in range(options.max_iter + options.secondary_max_iter + 1):
        if run.over_budget():
            return run.ending(Status.time_limit, f"{options.max_run_s:g} s used by iteration {k}.")
        t_iter = time.perf_counter()
        point = evaluate(run, k, lam, task)
        if not isinstance(point, Point):
            return run.ending(Status.integrator_failure, f"Iteration {k}: {point.message}")
        err, value = point.err, point.value
        e_first = err if e_first is None else e_first
        if not np.isfinite(err) or err > DIVERGENCE_FACTOR * max(e_first, 1.0):
            record(run, k, err, value, np.nan, np.nan, point.sim, t_iter)
            return run.ending(Status.diverged, f"Iteration {k}: |0e| = {err:.3g} from {e_first:.3g}.")
        run.consider(lam, err, point.y, k)
        if point.meets(options.tol):
            ending = run.at_target(point, k)
            if ending is not None:
                record(run, k, err, value, 0.0, np.nan, point.sim, t_iter)
                return ending
        elif k >= options.max_iter:
            record(run, k, err, value, np.nan, np.nan, point.sim, t_iter)
            done = f"|0e| = {err:.3g} after {k} iterations. {unmet(point.checks)}".strip()
            return run.ending(Status.max_iterations, done)
        j0 = c @ point.sim.jacobian
        cond = mobility_condition(j0, point.j1)
        if not np.isfinite(cond) or cond > SINGULAR_COND:
            record(run, k, err, value, np.nan, cond, point.sim, t_iter)
            return run.ending(Status.singular, f"Iteration {k}: cond(0G) = {cond:.3g}.")
        if point.rows is None:
            step = ecsa_step(j0, point.e0, point.j1, value, options.decay)
        else:  # a stack of tasks (Eq. 23)
            step = stack_step(j0, point.e0, point.rows, *rates(task, options.decay[1]), options.decay[0])
        record(run, k, err, value, float(np.linalg.norm(step)), cond, point.sim, t_iter)
        lam = lam - step
        if not np.linalg.norm(lam) <= LAMBDA_GROWTH * lam_scale:
            return run.ending(
                Status.diverged, f"Iteration {k}: |lambda| = {np.linalg.norm(lam):.3g}, from {lam_scale:.3g}."
            )
    return run.ending(Status.max_iterations, "")
