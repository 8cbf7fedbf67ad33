"""``learning``: identify the ground online, re-plan on what was learned, track with nmpc.

At each sample t_k, with the state measured at t_j (j <= k):
1. **Identify.** The last measured interval goes to :class:`slipplan.tracking.identification.Identifier`:
   a bank of the seven Table 2 curves, each with its own fitted mass, scored over the last
   ``window`` intervals, names a surface once the scores tell them apart (``excitation``); a
   regularised fit over the last ``memory`` intervals then refines the curve's scale, its shape and
   the mass.  Until a surface is named the estimate holds (at the start: the nominal model).
2. **Drive.** The plan's own held torques are applied open loop while the learned model predicts
   that they end within ``replan_threshold`` of the target: before the ground is identified (nmpc
   on a wrong model is what carries a robot off its plan), and after, where the plan still does
   its job (feedback would only feed the pose noise back); nmpc tracks a plan past the torque
   limit from the start.  A re-planned motion that meets the target on the learned model is tracked
   by :mod:`~slipplan.tracking.controllers.nmpc` (its settings are this controller's ``iterations``
   ... ``max_steps``) predicting with the learned model, which the identification keeps refining
   (its torque plus :func:`~slipplan.tracking.reference.hold_offset`: where it keeps the plan, the plan's);
   a step of nmpc stands only if the learned model predicts that the new coefficients end closer to
   the target than the old ones (or alone keep the torque limit) and keep the margin of the plan's
   discs at every remaining sample (else it is undone: ``undone`` counts them), so that noise
   cannot walk it away, nor into a disc.
3. **Re-plan.** Once a surface is named, if the learned model predicts from the measured state that
   the current plan ends farther than ``replan_threshold`` from the target, or enters a disc's
   margin, a re-plan starts (:mod:`slipplan.tracking.replan`, with the plan's constraint tasks:
   :mod:`slipplan.tracking.constraints`): it plans from the state predicted at t_k+d, d =
   ``replan_delay``, and until t_k+d the current plan's torques are applied unchanged.  From t_k+d
   the new plan, if it ends closer than the current one on the learned model and within the torque
   limit, is tracked by a new nmpc on the learned model when it meets the target there; a new plan
   that only gets closer is driven open loop (its held torques).  When no plan meets the target
   (the planner does not converge), the controller drives open loop whichever torques the learned
   model says end closest: the new plan's or the current plan's, so that on unreachable ground it
   ends as close as it can rather than let nmpc chase a target out of reach.  At most ``max_replans``
   start, none with less than ``min_horizon`` s left, none within ``window`` samples of the last.

It filters the measured pose itself (``filters_pose``: the loop sends it as measured; its torques follow
its own re-plans, so the loop's slip guard leaves them alone: ``follows_reference``): pose = prediction
+ ``pose_gain`` (measured - prediction), the learned model's held step from the last filtered state.
The identification is given these states, the heading dead-reckoned from the start (trapezoid of l theta_dot).

Every re-plan is recorded in ``replans`` and the estimate at every sample in ``estimates``.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.problem import PlannerOptions
from slipplan.simulation.sampled import held_step, predict
from slipplan.tracking import replan as replanning
from slipplan.tracking.constraints import clear_enough, clearance, constraint_task, unknown_clearance
from slipplan.tracking.controllers import nmpc
from slipplan.tracking.identification import PEAK_FRICTION_MAX, Identifier, Interval, learned_model
from slipplan.tracking.reference import hold_offset
from slipplan.validation import Interval as Bound
from slipplan.validation import check_fields

LABEL = "learning"  # as the figures and tables print it
STATELESS = False
TRIALS = True  # it learns across trials (tracking.trials): slipplan.tracking.trials
BOUNDS = {
    **nmpc.BOUNDS,
    "window": Bound(2, 1000, integer=True),  # intervals the bank scores
    "memory": Bound(2, 1e5, integer=True),  # intervals the refinement fits
    "excitation": Bound(0.0, 1.0),  # (m/s)^2 per interval: the score gap that names a surface
    "replan_threshold": Bound(0.0, 1e3),  # m: a predicted miss beyond this starts a re-plan
    "replan_delay": Bound(1, 1e4, integer=True),  # samples from a re-plan's start to its torques
    "max_replans": Bound(0, 1000, integer=True),
    "min_horizon": Bound(0.0, 1e4),  # s: no re-plan with less time left
    "replan_max_iter": Bound(1, 1e4, integer=True),  # the robust planner's iterations
    "pose_gain": Bound(0.0, 1.0, lo_open=True),  # the pose filter's gain (1: the measured pose itself)
    "peak_friction_max": Bound(0.5, 10.0),  # the refined curve's peak friction stays below it
}


@dataclass(frozen=True)
class Settings(nmpc.Settings):
    tail_samples: int = 0  # nmpc's held tail off: near T it asks for torques past the motors' limit
    trust_radius: float = 0.3  # nmpc's steps on the learned model, |d| <= 0.3 max(|lambda|, 1): cautious
    window: int = 4
    memory: int = 8
    excitation: float = 1e-12
    replan_threshold: float = 0.02
    replan_delay: int = 2
    max_replans: int = 8
    min_horizon: float = 0.5
    replan_max_iter: int = 30
    pose_gain: float = 0.1
    peak_friction_max: float = PEAK_FRICTION_MAX

    def __post_init__(self) -> None:
        super().__post_init__()
        check_fields("controller", self, BOUNDS)

    def nmpc_settings(self) -> nmpc.Settings:
        return nmpc.Settings(**{f.name: getattr(self, f.name) for f in dataclasses.fields(nmpc.Settings)})


@dataclass
class _Pending:
    """A re-plan started at ``sample``: the torques committed until ``effective``, and what follows."""

    sample: int
    effective: int
    torques: np.ndarray  # (d, 2): applied over samples sample .. effective - 1
    inner: nmpc.Controller | None = None  # the new plan's tracker (None: the current one goes on)
    open_torques: np.ndarray | None = None  # (N - effective, 2): driven open loop from effective on


class Controller:
    filters_pose, follows_reference = True, False  # the module docstring's last paragraph

    def __init__(self, reference, settings: Settings = Settings()) -> None:
        self.reference, self.settings = reference, settings
        self.nominal = reference.problem.model
        self.limit, self.constraint = self.nominal.robot.torque_limit, constraint_task(reference.problem.task)
        self.ts, n = reference.sample_period, reference.n_samples
        fits = (settings.window, settings.excitation, settings.memory, settings.peak_friction_max)
        self.identifier = Identifier(self.nominal, self.ts, reference.options, *fits, reference.planned_peak)
        self.inner, self.offset = nmpc.Controller(reference, settings.nmpc_settings()), 0
        self.hold_offset = self.inner.torque_offset = hold_offset(reference)
        within = np.max(np.abs(reference.u)) <= self.limit  # until identified the plan, or nmpc if past
        self.open_torques: np.ndarray | None = reference.u if within else None
        self.open_start = self.retired_failures = 0
        self.measured: dict[int, np.ndarray] = {}  # sample -> the filtered state
        self.reckoned, self.heading = {}, {}  # ... with the dead-reckoned heading; that heading
        self.applied = np.zeros((n, 2))
        self.pending, self.replans = None, []  # the re-plan under way (a _Pending); every Replan started
        self.committed: list[np.ndarray] = []  # per re-plan: the torques applied until it took effect
        self.switches: list[int] = []  # the samples where a new plan's torques were first applied
        self.estimates: list = []  # the estimate at each sample
        self.last_start, self.undone = -(10**9), 0  # the last re-plan's start; nmpc steps the guard undid
        self._errors: dict = {}  # (controller, sample, coefficients, model, state) -> (miss, clearance)

    @property
    def failures(self) -> int:
        return self.retired_failures + self.inner.failures

    def _filtered(self, j: int, x_measured: np.ndarray) -> np.ndarray:
        """The measured state with its pose blended with the one-step prediction from the last estimate:
        pose = prediction + pose_gain (measured - prediction); the rates are the measured ones."""
        if j - 1 not in self.measured:
            return x_measured
        step = held_step(self.nominal, self.applied[j - 1], self.measured[j - 1], self.ts,
                         options=self.inner.options, p=self.inner.p)  # fmt: skip
        if not step.success:
            return x_measured
        x = x_measured.copy()
        x[:3] = step.x[:3] + self.settings.pose_gain * (x_measured[:3] - step.x[:3])
        return x

    def _dead_reckoned(self, j: int, x: np.ndarray) -> np.ndarray:
        """``x`` with l theta dead-reckoned from the plan's start: the trapezoid of the measured (exact)
        l theta_dot.  What the identification is given: a heading measured with noise would turn the
        exact velocities into a lateral slip that is not there."""
        if j == 0:
            self.heading[0] = self.reference.problem.x0[2]
        elif j - 1 in self.heading:
            self.heading[j] = self.heading[j - 1] + 0.5 * self.ts * (self.measured[j - 1][7] + x[7])
        out = x.copy()
        out[2] = self.heading.get(j, x[2])
        return out

    def control(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        x_measured = self._filtered(j, x_measured)
        reckoned = self._dead_reckoned(j, x_measured)
        if j - 1 in self.reckoned:
            self._identify(Interval(self.reckoned[j - 1], self.applied[j - 1], reckoned))
        self.measured[j], self.reckoned[j] = x_measured, reckoned
        self.estimates.append(self.identifier.estimate)
        if self.pending is not None and k == self.pending.effective:
            self._take_effect(self.pending)
        if self.pending is not None:
            u = wanted = self.pending.torques[k - self.pending.sample]
        else:
            wanted = self._track(k, j, x_measured)
            u = np.clip(wanted, -self.limit, self.limit)  # what the loop applies (and counts as clipped)
            if self._should_replan(k, j, x_measured):
                self._start_replan(k, j, x_measured, u)
        self.inner.applied[k - self.offset] = u  # what was applied, within the robot's limit
        self.applied[k] = u
        return wanted

    def _identify(self, interval: Interval) -> None:
        estimate = self.identifier.update(interval)
        if estimate.surface is not None:
            self.inner.p = learned_model(self.nominal, estimate).pack()

    def _track(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        if self.open_torques is not None:
            return self.open_torques[k - self.open_start]
        local_k, local_j = k - self.offset, j - self.offset
        if local_j < 0:  # a late measurement from before the new plan: its own torque
            return self.inner.reference.u[local_k]
        inner, before = self.inner, self.inner.lam.copy()
        u = inner.control(local_k, local_j, x_measured)
        if inner.held is not None:  # nmpc's held tail: its own torques
            return u
        if not np.array_equal(inner.lam, before):  # the guard: the step stands if it ends closer, clear
            after, (moved, clear) = inner.lam, self._prediction(j, x_measured)  # (or only it keeps the limit)
            inner.lam = before
            error, clear_before = self._prediction(j, x_measured)
            into_limit = inner.past_limit(local_k, before) and not inner.past_limit(local_k, after)
            if (into_limit or moved <= error) and clear_enough(clear, clear_before):
                inner.lam = after
            else:
                self.undone += 1
                u = before.reshape(inner.basis.n_inputs, inner.basis.n_per_input) @ inner._hold[local_k]
        return u + self.hold_offset[local_k]

    def _prediction(self, k: int, x: np.ndarray) -> tuple[float, float]:
        """(|y(T) - y_d|, the discs' clearance) of the current plan's coefficients from state ``x`` at
        sample k on the learned model (once per sample and coefficients: the guard and the re-plan
        check ask for the same one)."""
        key = (id(self.inner), k, self.inner.lam.tobytes(), self.inner.p.tobytes(), x.tobytes())
        if key not in self._errors:
            if len(self._errors) > 8:  # a few per sample: the older samples' are never asked again
                self._errors.clear()
            self._errors[key] = self._predicted(k, x)
        return self._errors[key]

    def _predicted(self, k: int, x: np.ndarray) -> tuple[float, float]:
        inner = self.inner
        times = inner.reference.t[k - self.offset :]
        if times.size < 2:
            return 0.0, clearance(x[None, :2], self.constraint)
        pred = predict(inner.model, inner.basis, inner.lam, x, times, sensitivity=False,
                       options=inner.options, p=inner.p)  # fmt: skip
        if not pred.success:
            return np.inf, unknown_clearance(self.constraint)
        miss = float(np.linalg.norm(output(pred.x[-1], inner.p) - self.reference.problem.target))
        return miss, clearance(pred.x[:, :2], self.constraint)

    def _should_replan(self, k: int, j: int, x_measured: np.ndarray) -> bool:
        s, n = self.settings, self.reference.n_samples
        if self.identifier.estimate.surface is None or len(self.replans) >= s.max_replans:
            return False
        if k - self.last_start < s.window or (n - k - s.replan_delay) * self.ts < s.min_horizon:
            return False
        if self.inner.held is not None:  # in nmpc's held tail
            return False
        if self.open_torques is not None and self.replans:
            return True  # driving the closest plan open loop: from a later state a plan may reach
        miss, clear = self._prediction(j, x_measured)
        return miss > s.replan_threshold or clear < 0.0

    def _current_torques(self, k: int) -> np.ndarray:
        """The held torques the current plan gives samples k .. N - 1 without further feedback."""
        if self.open_torques is not None:
            return self.open_torques[k - self.open_start :]
        inner, local = self.inner, k - self.offset
        coefficients = inner.lam.reshape(inner.basis.n_inputs, inner.basis.n_per_input)
        return inner._hold[local:] @ coefficients.T + self.hold_offset[local:]

    def _start_replan(self, k: int, j: int, x_measured: np.ndarray, u_k: np.ndarray) -> None:
        s, ref, inner = self.settings, self.reference, self.inner
        self.last_start, effective = k, k + s.replan_delay
        current = self._current_torques(k)
        self.pending = pending = _Pending(k, effective, np.array([u_k, *current[1 : s.replan_delay]]))
        self.committed.append(pending.torques)
        model = learned_model(self.nominal, self.identifier.estimate)
        chain = np.vstack([self.applied[j:k], pending.torques])
        x_start = replanning.predicted_state(model, x_measured, chain, self.ts, inner.options, model.pack())
        if x_start is None:  # the learned model cannot predict the state where the plan would start
            self.replans.append(replanning.Replan(k, effective, "prediction_failure", 0, np.inf, np.inf,
                                                  np.nan, 0.0, False))  # fmt: skip
            return
        shift = ref.t[effective] - ref.t[self.offset]  # the current plan's local time at t_k+d

        def current_torque(t):
            return inner.basis.controls(t + shift, inner.lam)

        problem = replanning.remaining_problem(model, x_start, ref.problem.target, inner.basis.order,
                                               ref.t[-1] - ref.t[effective], current_torque,
                                               self.constraint)  # fmt: skip
        rest = current[s.replan_delay :]
        outcome = replanning.held_outcome(model, x_start, rest, ref.problem.target, self.ts, inner.options,
                                          self.constraint)  # fmt: skip
        opts = PlannerOptions(method="robust", max_iter=s.replan_max_iter, simulation=inner.options)
        new, record = replanning.replan(problem, outcome, opts, self.limit, k, effective, self.ts, ref.hold)
        self.replans.append(record)
        if new is not None and record.predicted_error < opts.tol:
            pending.inner = nmpc.Controller(new, s.nmpc_settings())
        elif new is not None:
            pending.open_torques = new.u
        elif record.status not in ("kept", "rejected (converged)"):  # no plan meets the target
            pending.open_torques = rest

    def _take_effect(self, pending: _Pending) -> None:
        self.pending = None
        if pending.inner is not None or pending.open_torques is not None:
            self.switches.append(pending.effective)
        if pending.inner is not None:
            self.retired_failures += self.inner.failures
            self.inner, self.offset, self.open_torques = pending.inner, pending.effective, None
            self.hold_offset = self.inner.torque_offset = hold_offset(pending.inner.reference)
        elif pending.open_torques is not None:
            self.open_torques, self.open_start = pending.open_torques, pending.effective
