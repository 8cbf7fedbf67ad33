"""Levenberg-Marquardt on the endpoint map, with an acceptance test (``planner.method=robust``).

A step lambda -= 0J^T (0G + mu I)^-1 0e is accepted only if |0e| does not grow (once the primary
task is met: or stays below tol / 2).  mu = damping * trace(0G)/3 shrinks by ``damping_factor``
after an accepted step and grows by it after a rejected one; past ``damping_max`` the run ends
``infeasible``.  Each step lies in a trust region in lambda: one longer than
``trust_radius`` * max(|lambda|, 1) is shortened to that length, so that one accepted step cannot
carry the torques far from where the linearisation held (on ice an undamped first step of
|dlambda| = 240, ~170 N m, left a reachable target at a stall).  The secondary task's step goes
through the damped null-space projector I - 0J^T (0G + mu I)^-1 0J
(:func:`slipplan.planning.steps.damped_step`) and is dropped from a rejected trial first; a stack's
(:mod:`slipplan.planning.stack`) is quartered first, and within CORRECTION_RADIUS tol of the target a
rejected trial gets one damped step of the primary task alone and is accepted if it then passes and
lowers the highest unmet task of the stack (a second-order correction).  One
record per simulation: its |0e|, the step and damping that produced its lambda, and whether it
was accepted.
"""

from __future__ import annotations

import time

import numpy as np

from slipplan.model.dynamics import output_matrix
from slipplan.planning.constraint import unmet
from slipplan.planning.objectives import SecondaryTask
from slipplan.planning.problem import Status
from slipplan.planning.run import Ending, Point, Run, evaluate, log, record
from slipplan.planning.stack import rates, stack_step
from slipplan.planning.steps import damped_step

NEEDS_TASK = False  # runs without a secondary objective
#: What to try when the run ends so (only keys this method reads).
ADVICE = {Status.max_iterations: "Raise planner.max_iter or planner.trust_radius."}
LAMBDA_GROWTH = 1e3  # a trial |lambda| this many times max(|lambda0|, 1) is rejected unsimulated
MIN_DAMPING = 1e-12  # the relative damping never shrinks below this
MIN_SHARE = 0.01  # a stack's step is dropped once quartered below this share of itself
CORRECTION_RADIUS = 10.0  # a stack's rejected trial from within this many tol of the target is corrected


def iterate(run: Run, task: SecondaryTask | None) -> Ending:
    """Damped steps from ``problem.lambda0`` until |0e| < tol, the budget, or no step reduces |0e|."""
    problem, options = run.problem, run.options
    run.secondary_phase = options.stop_rule == "secondary" and task is not None
    damping, k = options.damping0, 0
    t_iter = time.perf_counter()
    point = evaluate(run, 0, problem.basis.check(problem.lambda0).copy(), task)
    if not isinstance(point, Point):
        return run.ending(Status.integrator_failure, f"Iteration 0: {point.message}")
    record(run, 0, point.err, point.value, 0.0, np.nan, point.sim, t_iter)
    while True:
        run.consider(point.lam, point.err, point.y, k)
        if point.meets(options.tol):
            ending = run.at_target(point, k)
            if ending is not None:
                return ending
        if k >= options.max_iter + (options.secondary_max_iter if run.met else 0):
            done = f"|0e| = {point.err:.3g} after {k} trial steps ({len(run.history)} simulated)."
            done = f"{done} {unmet(point.checks)}"
            return run.ending(Status.max_iterations, done.strip())
        ending, point, k, damping = _accepted_step(run, point, k, damping, task)
        if ending is not None:
            return ending


def _accepted_step(run: Run, point: Point, k: int, damping: float, task):
    """Trial steps from ``point`` until one is accepted: (None, new point, k, damping) or (ending, ...)."""
    options = run.options
    lam_scale = max(float(np.linalg.norm(run.problem.lambda0)), 1.0)
    j0 = output_matrix(run.p) @ point.sim.jacobian
    g = j0 @ j0.T
    scale = max(float(np.trace(g)) / g.shape[0], 1e-300)
    with_task, share = task is not None, 1.0  # share: of a stack's step, quartered on each rejection
    while True:
        if run.over_budget():
            return (
                run.ending(Status.time_limit, f"{options.max_run_s:g} s used by simulation {k}."),
                point,
                k,
                0,
            )
        if damping > options.damping_max or not np.all(np.isfinite(g)):
            return _no_step_reduces(run, point, k), point, k, damping
        j1 = point.j1 if with_task else None
        radius = options.trust_radius * max(float(np.linalg.norm(point.lam)), 1.0)
        step = _in_trust_region(_step(j0, point, j1, task, share * options.decay[1], damping * scale), radius)
        k, t_iter = k + 1, time.perf_counter()
        trial_lam = point.lam - step
        grown = not np.linalg.norm(trial_lam) <= LAMBDA_GROWTH * lam_scale
        trial = None if grown else evaluate(run, k, trial_lam, task)
        if grown:
            log.info("trial step %d: |lambda| = %.3g, past %g x max(|lambda0|, 1): rejected unsimulated",
                     k, np.linalg.norm(trial_lam), LAMBDA_GROWTH)  # fmt: skip
        near = run.met is not None or (bool(point.checks) and point.err < options.tol)  # only tasks left
        ok = isinstance(trial, Point) and (trial.err <= point.err or (near and trial.err < 0.5 * options.tol))
        if isinstance(trial, Point):
            it = record(
                run, k, trial.err, trial.value, float(np.linalg.norm(step)), np.nan, trial.sim, t_iter
            )
            it.accepted, it.damping = ok, damping * scale
        correct = point.rows is not None and point.err < CORRECTION_RADIUS * options.tol
        if not ok and with_task and correct and isinstance(trial, Point):
            trial, k = _corrected(run, k, trial, damping * scale, task), k + 1  # back onto the target
            ok = (
                isinstance(trial, Point)
                and _gains(trial, point)
                and (trial.err <= point.err or (near and trial.err < 0.5 * options.tol))
            )
            if isinstance(trial, Point):
                run.history[-1].accepted = ok
        if ok:
            return None, trial, k, max(damping / options.damping_factor, MIN_DAMPING)
        if with_task and point.rows is not None and share > MIN_SHARE and any(v > 0 for v, _ in point.rows):
            share *= 0.25  # a stack's step shrinks before it is dropped: it may be all that is left to do
        elif with_task:
            with_task = False  # drop the secondary part of the trial step first
        else:
            damping *= options.damping_factor


def _corrected(run: Run, k: int, trial: Point, mu: float, task):
    """A stack's rejected trial moved back toward the target by one damped step of the primary task
    alone (a second-order correction: the task's step left the linearisation of 0e), or None."""
    t_iter = time.perf_counter()
    j0 = output_matrix(run.p) @ trial.sim.jacobian
    correction = damped_step(j0, trial.e0, None, 0.0, 0.0, mu)
    point = evaluate(run, k + 1, trial.lam - correction, task)
    if not isinstance(point, Point):
        return None
    it = record(
        run, k + 1, point.err, point.value, float(np.linalg.norm(correction)), np.nan, point.sim, t_iter
    )
    it.damping = mu
    return point


def _gains(trial: Point, point: Point) -> bool:
    """The trial lowers the highest-priority task of the stack that ``point`` leaves unmet (1K > 0)."""
    for (before, _), (after, _) in zip(point.rows, trial.rows, strict=True):
        if before > 0:
            return after < before
    return False


def _step(j0, point: Point, j1, task, gamma1: float, mu: float) -> np.ndarray:
    """The damped step: Eq. 47's (:func:`damped_step`) or, for a stack, the recursive one (Eq. 23)."""
    if point.rows is None or j1 is None:
        return damped_step(j0, point.e0, j1, point.value, gamma1, mu)
    return stack_step(j0, point.e0, point.rows, *rates(task, gamma1), 1.0, mu)


def _in_trust_region(step: np.ndarray, radius: float) -> np.ndarray:
    """``step`` shortened to length ``radius`` if it is longer."""
    length = float(np.linalg.norm(step))
    return step * (radius / length) if length > radius else step


def _no_step_reduces(run: Run, point: Point, k: int) -> Ending:
    return run.ending(
        Status.infeasible,
        f"No step reduces |0e| = {point.err:.3g} (the damping passed planner.damping_max after "
        f"{k} trial steps, {len(run.history)} simulated): the target is not reachable from here in "
        "this basis. Raise scenario.T or basis.order, move scenario.target, or try another lambda0.",
    )
