"""The closed loop: a sampled controller driving a plant under a zero-order hold.

At each t_k = k Ts the controller receives the measured state (the true state plus the
options' pose noise, its pose filtered on the exact rates: :mod:`slipplan.tracking.estimator`,
``delay_samples`` late) and returns torques held over [t_k, t_k+1), which the slip guard
(:mod:`slipplan.tracking.traction`) may bring back to the reference's on a wheel that slips past
every surface's peak; the
plant (:mod:`slipplan.tracking.plant`) gives the state at t_k+1.  A true model given as a
:class:`~slipplan.model.params.SlipModel` is integrated over the interval with the reference's
integrator options (:func:`slipplan.simulation.sampled.held_step`: the tolerances, step budget and
fallback of planning); the MuJoCo plant simulates the robot there instead.  No applied torque
exceeds :func:`torque_limit` (the nominal robot's motors, and ``tracking.torque_limit`` where
that is smaller): a controller's wish is clipped to it.  Every
applied torque is stored, so the run can be replayed open loop.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import time
from dataclasses import dataclass

import numpy as np

from slipplan.model.dynamics import N_STATE
from slipplan.model.params import P_HALF_AXLE, SlipModel
from slipplan.planning.problem import PlanningProblem
from slipplan.simulation.augmented import INTEGRAL_NAMES
from slipplan.simulation.blas import one_thread
from slipplan.tracking.estimator import pose_filter
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.plant import Plant, as_plant
from slipplan.tracking.reference import SampledReference
from slipplan.tracking.traction import slip_guard
from slipplan.validation import require


class LoopStatus(enum.Enum):
    """How a closed-loop run ended; each value is its message."""

    completed = "The closed loop ran to T."
    plant_failure = "The plant's simulation failed; the run ends at the last sample it reached."


@dataclass
class ClosedLoop:
    """One closed-loop run, sampled at t_k; the arrays end where the run ended."""

    t: np.ndarray  # (n + 1,) the samples reached
    x: np.ndarray  # (n + 1, 10) the true states
    measured: np.ndarray  # (n, 10) what the controller was sent at each sample (slipplan.tracking.estimator)
    u: np.ndarray  # (n, 2) the torques applied over [t_k, t_k+1)
    saturated: np.ndarray  # (n,) bool: u_k was clipped to the torque limit
    guarded: np.ndarray  # (n,) bool: the slip guard gave a wheel the reference's torque at t_k
    torque_limit: float  # [N m] the limit in force (:func:`torque_limit`)
    compute_s: np.ndarray  # (n,) the controller's wall time at each sample (a measurement only)
    integrals: dict[str, float]  # Table 3's four integrals over the run, on the true model
    status: LoopStatus
    message: str
    plant_lift: float = math.nan  # [m] the MuJoCo chassis' largest rise off the floor (NaN: no such plant)


def measurement_noise(options: TrackingOptions, n: int, half_axle: float) -> np.ndarray:
    """(n, 10): Gaussian noise on x, y (sigma ``position_noise``) and l theta (l ``heading_noise``)."""
    noise = np.zeros((n, N_STATE))
    if options.noisy:
        rng = np.random.default_rng(options.seed)
        sigma = np.array([options.position_noise, options.position_noise, half_axle * options.heading_noise])
        noise[:, :3] = rng.standard_normal((n, 3)) * sigma
    return noise


def torque_limit(reference: SampledReference, options: TrackingOptions) -> float:
    """The largest |u_i| [N m] a closed loop applies: the nominal robot's ``torque_limit``, or
    ``options.torque_limit`` where that is set and smaller."""
    limit = reference.problem.model.robot.torque_limit
    return limit if options.torque_limit is None else min(limit, options.torque_limit)


def limited_problem(problem: PlanningProblem, options: TrackingOptions) -> PlanningProblem:
    """``problem`` with its robot's ``torque_limit`` lowered to ``options.torque_limit`` where that is
    smaller (else ``problem`` itself): the reference sampled from it gives every controller's steps,
    re-plans and plannability the limit the loop applies (:func:`torque_limit`)."""
    robot = problem.model.robot
    if options.torque_limit is None or options.torque_limit >= robot.torque_limit:
        return problem
    model = dataclasses.replace(
        problem.model, robot=dataclasses.replace(robot, torque_limit=options.torque_limit)
    )
    return dataclasses.replace(problem, model=model)


@one_thread  # the same numbers at any BLAS thread count (slipplan.simulation.blas)
def closed_loop(
    reference: SampledReference, controller, plant: SlipModel | Plant, options: TrackingOptions
) -> ClosedLoop:
    """Drive ``plant`` (a plant, or a true model: :func:`slipplan.tracking.plant.as_plant`) from the
    plan's start with ``controller`` (built on ``reference``) to T.

    The sample period is the reference's grid, which ``options.sample_period`` must be."""
    n, ts = reference.n_samples, reference.sample_period
    require(
        options.sample_period == ts,
        "tracking.sample_period",
        f"the reference is sampled at {ts:g} s, got {options.sample_period:g}",
    )
    plant = as_plant(plant, reference.options)
    p = plant.model.pack()
    noise = measurement_noise(options, n, p[P_HALF_AXLE])
    x = np.empty((n + 1, N_STATE))
    x[0] = reference.problem.x0
    sent, u = np.empty((n, N_STATE)), np.empty((n, 2))
    estimator = pose_filter(options, p[P_HALF_AXLE], controller)
    saturated, guards, compute = np.zeros(n, dtype=bool), np.zeros(n, dtype=bool), np.empty(n)
    guard = slip_guard(options, reference, controller)
    totals = dict.fromkeys(INTEGRAL_NAMES, 0.0)
    limit = torque_limit(reference, options)
    status, message, reached = LoopStatus.completed, LoopStatus.completed.value, n
    plant.start(x[0])
    for k in range(n):
        sent[k] = estimator.update(x[k] + noise[k])
        j = max(k - options.delay_samples, 0)
        start = time.perf_counter()
        wanted = np.asarray(controller.control(k, j, sent[j]), dtype=float)
        compute[k] = time.perf_counter() - start
        wanted, guards[k] = guard.apply(wanted, k, j, sent[j])
        u[k] = np.clip(wanted, -limit, limit)
        saturated[k] = bool(np.any(u[k] != wanted))
        step = plant.step(u[k], ts)
        if not step.success:
            status, reached = LoopStatus.plant_failure, k
            message = f"{LoopStatus.plant_failure.value} At t = {k * ts:g} s: {step.message}"
            break
        x[k + 1] = step.x
        for name in INTEGRAL_NAMES:
            totals[name] += step.integrals[name]
    m = reached
    return ClosedLoop(
        reference.t[: m + 1],
        x[: m + 1],
        sent[:m],
        u[:m],
        saturated[:m],
        guards[:m],
        limit,
        compute[:m],
        totals,
        status,
        message,
        float(getattr(plant, "largest_lift", math.nan)),
    )
