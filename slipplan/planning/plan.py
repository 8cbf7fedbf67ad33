"""``plan``: run one planning method on a problem, then simulate the plan it returns (Sect. 3).

The loop never raises on a numerical failure and never runs past its time budget: the result's
status says what happened, and a run that does not converge returns the iterate with the
smallest primary error it reached.
"""

from __future__ import annotations

import logging
import time

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.methods import METHODS
from slipplan.planning.problem import PlannerOptions, PlanningProblem, PlanResult, Status
from slipplan.planning.reachability import out_of_reach
from slipplan.planning.run import Run
from slipplan.validation import InvalidValue, require

log = logging.getLogger("slipplan.planning")
N_OUTPUT = 401  # samples of the returned plan's trajectory (config key n_output)


def validate(problem: PlanningProblem, options: PlannerOptions) -> None:
    """:class:`InvalidValue` naming the key if ``options`` cannot run on ``problem``."""
    if options.method not in METHODS:
        raise InvalidValue(f"planner.method: must be one of {tuple(METHODS)}, got {options.method!r}")
    require(
        not METHODS[options.method].NEEDS_TASK or problem.task is not None,
        "planner.method",
        f"{options.method!r} needs a secondary objective: objective=energy or objective=slip",
    )


def plan(
    problem: PlanningProblem, options: PlannerOptions = PlannerOptions(), *, n_output: int = N_OUTPUT
) -> PlanResult:
    """Run ``options.method`` from ``problem.lambda0``, then simulate its plan on ``n_output`` samples.

    Returns the converged iterate (with ``stop_rule="secondary"``: the last one with |0e| < tol),
    or, if the run fails, the iterate with the smallest |0e|.
    """
    validate(problem, options)
    method = METHODS[options.method]
    start = time.perf_counter()
    run = Run(problem, options, start + options.max_run_s)
    task = problem.task if options.decay[1] > 0 else None
    if problem.task is not None and task is None and not method.NEEDS_TASK:
        log.warning("secondary task %r is ignored: its decay rate gamma1 is 0", problem.task.name)
    unreachable = out_of_reach(problem.model, problem.x0, problem.target, problem.basis.horizon)
    if unreachable:
        status, secondary, detail = Status.infeasible, None, unreachable
    else:
        status, secondary, detail = method.iterate(run, task)
    lam, err, y, k_best = run.met or run.closest or (problem.lambda0, np.nan, np.full(3, np.nan), 0)
    if status is not Status.converged:
        detail = f"{detail} Stored: iteration {k_best}, the smallest |0e| = {err:.3g} reached.".strip()
    traj = run.simulate(k_best, lam, n_output=n_output) if n_output else None
    if not np.isfinite(err) and traj is not None and traj.success:  # nothing iterated (infeasible)
        y = output(traj.x_final, run.p)
        err = float(np.linalg.norm(y - problem.target))
    if traj is not None and not traj.success:
        status, detail = Status.integrator_failure, f"{detail} The returned plan's trajectory: {traj.message}"
    wall = time.perf_counter() - start
    log.info(
        "%s after %d iterations, |0e| = %.3e, %.2f s. %s", status.name, len(run.history), err, wall, detail
    )
    return PlanResult(
        status, lam, len(run.history), err, y, run.history, traj, wall,
        secondary_status=secondary,
        detail=detail,
        n_fallbacks=run.n_fallbacks,
        max_simulation_s=run.max_simulation_s,
        warm_start=run.warm_start,
        optimality=run.optimality,
    )  # fmt: skip
