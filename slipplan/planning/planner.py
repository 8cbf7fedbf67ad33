"""``plan``: run one planning method on a problem, then simulate the plan it returns (Sect. 3).

The loop never raises on a numerical failure and never runs past its time budget: the result's
status says what happened, and a run that does not converge returns the iterate with the
smallest primary error it reached.
"""

from __future__ import annotations

import logging
import math
import time

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.constraint import unmet
from slipplan.planning.methods import METHODS
from slipplan.planning.objectives import constraint_tasks
from slipplan.planning.obstacles import inside_a_margin, obstacle_task
from slipplan.planning.problem import N_OUTPUT, PlannerOptions, PlanningProblem, PlanResult, Status, validate
from slipplan.planning.reachability import out_of_reach, out_of_torque_reach
from slipplan.planning.run import Run
from slipplan.planning.torque import peak_torque
from slipplan.simulation.blas import one_thread

log = logging.getLogger("slipplan.planning")


@one_thread  # the same numbers at any BLAS thread count (slipplan.simulation.blas)
def plan(
    problem: PlanningProblem, options: PlannerOptions = PlannerOptions(), *, n_output: int = N_OUTPUT
) -> PlanResult:
    """Run ``options.method`` from ``problem.lambda0``, then re-simulate its plan on ``n_output`` samples.

    With ``options.decay[1]`` None (the default) a secondary task runs with its own decay rate
    ``problem.task.decay``; with 0 the task is ignored (a warning says so).

    Returns the converged iterate (with ``stop_rule="secondary"``: the last one with |0e| < tol),
    or, if the run fails, the iterate with the smallest |0e|.  The returned plan is re-simulated
    at a 100x tighter tolerance (:data:`VERIFY_FACTOR`); the stored trajectory, y(T), the error
    and the integrals are all of that one simulation, and a converged run whose re-simulation
    misses the tolerance ends ``unverified``.  With ``n_output=0`` nothing is re-simulated and
    y(T) and the error are the iterate's.
    """
    validate(problem, options)
    options = options.for_task(problem.task)  # gamma1 None: the task's own (PlannerOptions.decay)
    method = METHODS[options.method]
    start = time.perf_counter()
    run = Run(problem, options, start + (math.inf if options.max_run_s is None else options.max_run_s))
    task = problem.task if options.decay[1] > 0 else None
    if problem.task is not None and task is None and not method.NEEDS_TASK:
        log.warning("secondary task %r is ignored: its decay rate gamma1 is 0", problem.task.name)
    unreachable = out_of_reach(problem.model, problem.x0, problem.target, problem.basis.horizon)
    for limit in [t.limit for t in constraint_tasks(problem.task) if t.name == "torque_limit"][:1]:
        unreachable = unreachable or out_of_torque_reach(
            problem.model, problem.x0, problem.target, problem.basis.horizon, limit
        )
    if (discs := obstacle_task(problem.task)) is not None:
        unreachable = unreachable or inside_a_margin(discs, problem.target, "target", "scenario.target")
    if unreachable:
        status, secondary, detail = Status.infeasible, None, unreachable
    else:
        status, secondary, detail = method.iterate(run, task)
        detail = f"{detail} {method.ADVICE.get(status, '')} {_constraint_hint(run, status)}".strip()
    lam, err, y, k_best = run.met or run.closest or (problem.lambda0, np.nan, np.full(3, np.nan), 0)
    if status is not Status.converged and np.isfinite(err):
        detail = f"{detail} Stored: iteration {k_best}, the smallest |0e| = {err:.3g} reached.".strip()
    result = PlanResult(status, lam, len(run.history), err, y, run.history, None, 0.0, secondary, detail,
                        iterate_error=err)  # fmt: skip
    if n_output:
        _store_verified_trajectory(run, result, k_best, n_output)
    result.n_fallbacks, result.max_simulation_s = run.n_fallbacks, run.max_simulation_s
    result.warm_start, result.optimality = run.warm_start, run.optimality
    result.wall_s = time.perf_counter() - start
    log.info(
        "%s after %d iterations, |y(T) - y_d| = %.3e, %.2f s. %s",
        result.status.name, result.iterations, result.final_error, result.wall_s, result.detail,
    )  # fmt: skip
    return result


def _constraint_hint(run: Run, status: Status) -> str:
    """For a run with constraint tasks that used its budget: that they may be out of the basis's reach
    ('' otherwise)."""
    keys = {"obstacles": "objective.margin", "torque_limit": "objective.torque_limit"}
    relax = [keys[t.name] for t in constraint_tasks(run.problem.task) if t.name in keys]
    if status is not Status.max_iterations or not relax:
        return ""
    return (
        "If a constraint task is still broken, it may be out of this basis's reach: raise basis.order, "
        f"or relax {' or '.join(relax)}."
    )


#: The returned plan is re-simulated with rtol and atol this many times the run's.
VERIFY_FACTOR = 1e-2


def _store_verified_trajectory(run: Run, result: PlanResult, k_best: int, n_output: int) -> None:
    """The returned plan's dense re-simulation at the tighter tolerance: its y(T), error, status."""
    options = run.options.simulation.tightened(VERIFY_FACTOR)
    traj = run.simulate(k_best, result.lam, n_output=n_output, options=options)
    result.trajectory = traj
    if not traj.success:
        result.status = Status.integrator_failure
        result.detail = f"{result.detail} The returned plan's trajectory: {traj.message}".strip()
        return
    result.y_final = output(traj.x_final, run.p)
    result.final_error = float(np.linalg.norm(result.y_final - run.problem.target))
    if not np.isfinite(result.iterate_error):  # nothing was iterated (infeasible)
        result.detail += f" Stored: lambda0, which ends {result.final_error:.3g} from the target."
    tol = run.options.tol
    if result.status is Status.converged and not result.final_error < tol:
        result.status = Status.unverified
        result.detail = (
            f"{result.detail} Its iterate: |0e| = {result.iterate_error:.3g}; re-simulated: "
            f"{result.final_error:.3g} >= tol = {tol:g}."
        ).strip()
    result.checks = [t.check(traj, run.problem.basis, result.lam) for t in constraint_tasks(run.problem.task)]
    result.peak_torque = peak_torque(traj, run.problem.basis, result.lam)
    clearance = next((c.worst for c in result.checks if c.task == "obstacles"), np.nan)
    result.min_clearance = clearance if np.isfinite(clearance) else np.nan  # inf: a task without discs
    if result.status is Status.converged and unmet(result.checks):
        result.status = Status.constraint_unmet
        result.detail = f"{result.detail} {unmet(result.checks)}".strip()
    elif unmet(result.checks):
        result.detail = f"{result.detail} The stored plan: {unmet(result.checks)}"
