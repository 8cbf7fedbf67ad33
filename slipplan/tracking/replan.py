"""Re-planning the rest of a motion on a learned model, from a predicted state.

A re-plan started at sample k takes effect at sample k + d (d = ``replan_delay``), so it plans from
the state predicted at t_k+d: the chain of held steps on the learned model from the state measured
at t_j (j <= k) under the torques already applied and those committed until t_k+d
(:func:`predicted_state`).  The new plan is the project's own planner (``robust`` method) on the
learned model from that state to the target, in a Fourier basis of the plan's order over
[t_k+d, T] (:func:`remaining_problem`), warm-started from the current plan's remaining torques
projected onto that basis (:func:`projected`: least squares on a dense grid), with the plan's
constraint tasks (:func:`slipplan.tracking.constraints.constraint_task`: its discs keep their
margin).  If the current torques already meet the target on the learned model within the
planner's tolerance, the re-plan keeps them (status ``kept``).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import output
from slipplan.model.params import SlipModel
from slipplan.planning.planner import plan
from slipplan.planning.problem import PlannerOptions, PlanningProblem
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.sampled import held_step
from slipplan.tracking.constraints import clear_enough, clearance, with_torque_limit
from slipplan.tracking.reference import sample_plan

PROJECTION_POINTS = 200  # the dense grid of the warm start's least squares
#: robust's trust radius under a torque-limit task (as conf/experiment/obstacle_park.yaml's under its
#: disc): with the default 1.0 its steps overshoot the penalty, and on Fig. 3's problem at 0.7 N m it
#: ends at its iteration budget where with 0.3 it converges within the limit.
LIMITED_TRUST_RADIUS = 0.3


@dataclass(frozen=True)
class Replan:
    """One re-plan, as the tracking table's ``replans`` record it."""

    sample: int  # k: where it was started
    effective: int  # k + d: where its torques start
    status: str  # the planner's status; ``kept`` (the current plan meets the target); ``rejected (...)``
    # (no closer than the current plan, over the torque limit, inside a disc's margin); ``reference_failure``
    iterations: int
    predicted_error: float  # |y(T) - y_d| of the new plan's held torques on the learned model [m]
    current_error: float  # ... of the current plan's held torques from the same predicted state [m]
    peak_torque: float  # the new plan's largest |u| [N m]
    wall_s: float  # the planner's wall time (a measurement only: nothing depends on it)
    accepted: bool


def predicted_states(model: SlipModel, x_measured: np.ndarray, torques: np.ndarray, ts: float,
                     options: IntegratorOptions, p: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The states (len(torques) + 1, 10) of holding each row of ``torques`` for ``ts`` from
    ``x_measured``, that one first (None: a failure)."""
    states = [x_measured]
    for u in torques:
        step = held_step(model, u, states[-1], ts, options=options, p=p)
        if not step.success:
            return None
        states.append(step.x)
    return np.array(states)


def predicted_state(model: SlipModel, x_measured: np.ndarray, torques: np.ndarray, ts: float,
                    options: IntegratorOptions, p: np.ndarray) -> np.ndarray | None:  # fmt: skip
    """The state after holding each row of ``torques`` for ``ts`` from ``x_measured`` (None: a failure)."""
    states = predicted_states(model, x_measured, torques, ts, options, p)
    return None if states is None else states[-1]


def projected(torque, basis: FourierBasis) -> np.ndarray:
    """The coefficients of ``basis`` closest (least squares on a dense grid) to ``torque``: t -> (n, 2)."""
    t = np.linspace(0.0, basis.horizon, PROJECTION_POINTS)
    rows = basis.rows(t)
    coefficients, *_ = np.linalg.lstsq(rows, torque(t), rcond=None)  # (2p + 1, 2)
    return coefficients.T.ravel()


def remaining_problem(model: SlipModel, x_start: np.ndarray, target: np.ndarray, order: int,
                      horizon: float, torque, task=None) -> PlanningProblem:  # fmt: skip
    """Plan from ``x_start`` to ``target`` in ``horizon`` s, warm-started from ``torque`` (t -> (n, 2)),
    with the constraint task ``task`` (None: none)."""
    basis = FourierBasis(order=order, horizon=horizon)
    return PlanningProblem(model, x_start, target, basis, projected(torque, basis), task=task)


def held_outcome(model: SlipModel, x_start: np.ndarray, torques: np.ndarray, target: np.ndarray, ts: float,
                 options: IntegratorOptions, task=None) -> tuple[float, float]:  # fmt: skip
    """(|y(T) - y_d|, the clearance of ``task``'s discs: :func:`~slipplan.tracking.constraints.clearance`)
    of holding ``torques`` from ``x_start`` on ``model`` ((inf, -inf) if a step fails)."""
    p = model.pack()
    states = predicted_states(model, x_start, torques, ts, options, p)
    if states is None:
        return np.inf, -np.inf
    return float(np.linalg.norm(output(states[-1], p) - target)), clearance(states[:, :2], task)


def peak_torque(basis: FourierBasis, lam: np.ndarray) -> float:
    t = np.linspace(0.0, basis.horizon, PROJECTION_POINTS)
    return float(np.max(np.abs(basis.controls(t, lam))))


def replan(problem: PlanningProblem, current: tuple[float, float], options: PlannerOptions,
           torque_limit: float, sample: int, effective: int, ts: float, hold: str):  # fmt: skip
    """(the new plan's sampled reference or None, its :class:`Replan` record).

    ``current`` is the current plan's (error, clearance) (:func:`held_outcome`): its held torques
    from ``problem.x0`` on the learned model.  If it meets the target within tol and keeps the
    margin of ``problem.task``'s discs it is kept.  Otherwise the new plan is the robust planner's on
    ``problem``, brought to the sample grid with ``hold``
    (:func:`slipplan.tracking.reference.sample_plan`); where its torques pass ``torque_limit``, it
    is planned again with the limit as a torque-limit task below the plan's constraint tasks
    (:func:`limited_run`).  It is accepted only if its held torques end
    closer to the target than the current plan's, stay within ``torque_limit`` and keep the margin at
    every sample (or, where the current plan enters it, enter it no deeper)."""
    current_error, current_clear = current
    if current_error < options.tol and clear_enough(current_clear):
        peak = peak_torque(problem.basis, problem.lambda0)
        return None, Replan(sample, effective, "kept", 0, current_error, current_error, peak, 0.0, False)
    start = time.perf_counter()
    result, status, reference, error, peak = robust_reference(problem, options, ts, hold)
    if peak > torque_limit and (again := limited_run(problem, options, torque_limit)) is not None:
        result, status, reference, error, peak = robust_reference(*again, ts, hold)
    wall = time.perf_counter() - start
    clear = reference is not None and clear_enough(clearance(reference.x[:, :2], problem.task), current_clear)
    accepted = bool(error < current_error and peak <= torque_limit and clear)
    status = status if accepted or status == "reference_failure" else f"rejected ({status})"
    record = Replan(sample, effective, status, result.iterations, error, current_error, peak, wall, accepted)
    return (reference if accepted else None), record


def robust_reference(problem: PlanningProblem, options: PlannerOptions, ts: float, hold: str):
    """(the robust planner's result on ``problem``, its status, its sampled reference or None, that
    reference's terminal error (inf without one), its peak torque (NaN without one))."""
    result = plan(problem, dataclasses.replace(options, method="robust"), n_output=0)
    status, reference, error = result.status.name, None, np.inf
    if result.iterations and np.all(np.isfinite(result.lam)):  # 0: out of reach by the friction bound
        try:
            reference = sample_plan(
                problem, result.lam, ts, hold, tol=options.tol, options=options.simulation
            )
            error = reference.terminal_error
        except RuntimeError:  # its sampled reference failed on the learned model
            status = "reference_failure"
    peak = peak_torque(problem.basis, result.lam) if reference is not None else np.nan
    if reference is not None and reference.u.size:
        peak = max(peak, float(np.max(np.abs(reference.u))))
    return result, status, reference, error, peak


def limited_run(problem: PlanningProblem, options: PlannerOptions, limit: float):
    """(problem, options) of a run planned again within ``limit``: the problem with
    :func:`with_torque_limit`'s task, gamma1 the tasks' own and robust's trust radius at most
    :data:`LIMITED_TRUST_RADIUS`; None where the problem's constraint tasks already keep ``limit``."""
    task = with_torque_limit(problem.task, limit)
    if task is problem.task:
        return None
    radius = min(options.trust_radius, LIMITED_TRUST_RADIUS)
    limited = dataclasses.replace(options, decay=(options.decay[0], None), trust_radius=radius)
    return dataclasses.replace(problem, task=task), limited
