"""``nmpc``: receding-horizon re-planning on the nominal model, in the plan's Fourier basis.

At a sample t_j (every ``every`` samples) the controller predicts, from the measured state, the
nominal trajectory over [t_j, T] under its current coefficients lambda (warm start: the previous
sample's; at the start the plan's) with J = dx/dlambda at every remaining sample
(:func:`slipplan.simulation.sampled.predict`), and takes ``iterations`` task-priority Gauss-Newton
steps, as ECSA's Eq. 47 with a trajectory-tracking task:

    primary, the terminal task:   d1 = -J1^+ e1,   e1 = y(T) - y_d,  J1 = C J(T)
    secondary, tracking:          d2 = N1 (J2 N1)^+ (-(e2 + J2 d1)),  N1 = I - J1^+ J1,
                                  e2 = the stacked y(t_i) - y_ref(t_i) at the remaining samples

with the damped pseudo-inverse J^T (J J^T + mu I)^-1, mu = ``damping`` trace(J J^T) / rows, and the
step ``d1 + tracking_weight d2`` no longer than ``trust_radius`` max(|lambda|, 1).  The torque held
over [t_k, t_k+1) is the interval's mean of Ps(t) lambda (the prediction's impulse).

A plan with discs (the obstacle task, :mod:`slipplan.planning.obstacles`) keeps them: where the
predicted samples come within the margin (plus the task's aim offset), the step adds the obstacle
task's, in the null space of the terminal task, d3 = -N1 1J^T (1K + 1J d) / (1J N1 1J^T), with the task's
value and row on the predicted samples after the measured one
(:func:`slipplan.planning.obstacles.penalty`, weighted by the sample period), 1K taken after the
terminal step: to first order it clears the deficit without moving y(T).

Its steps keep the nominal robot's torque limit (``robot.torque_limit``): a step whose held torques
over the remaining samples would pass it is the same least-squares step with the limit as linear
inequalities, and over the held tail a bounded least squares (:mod:`slipplan.tracking.limits`).
Where the obstacle step would pass the limit, that QP also keeps each predicted sample near a disc
at the task's aim to first order, d_k + n_k^T J_xy d >= margin + offset: the discs come first.

Over the last ``tail_samples`` samples the prediction is exact for held torques: the decision
variables become the remaining held torques themselves (started from lambda's), the nominal
trajectory is the chain of held steps from the measured state with its A_j, B_j, and the step is
-G^+ e1 with G = C [Phi(N, j+1) B_j]_j (:func:`slipplan.tracking.reference.endpoint_jacobian`).
Near T a Fourier torque changes fast within one interval, and its held mean no longer does what
the continuous prediction promised; the held torques do.

With ``adapt`` (the ``adaptive_nmpc`` preset) the prediction model learns two scalars from the
measurements: kappa, which scales the friction curve mu(s) (c1 and c3), and the mass factor. At
each sample one damped Gauss-Newton step (share ``adapt_gain``) fits the model's one-step
prediction of the last interval to the measured velocities (noise-free: the noise is on the pose).
Without it the controller knows only the nominal model.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from slipplan.model.dynamics import output_matrix
from slipplan.model.params import with_friction_and_mass
from slipplan.planning.obstacles import AIM_OFFSET, obstacle_task, penalty
from slipplan.simulation.sampled import held_step, predict
from slipplan.tracking import limits
from slipplan.tracking.constraints import clearing_step
from slipplan.tracking.reference import SampledReference, endpoint_jacobian
from slipplan.validation import LIMITS, Interval, check_fields, require

LABEL = "nmpc"  # as the figures and tables print it
STATELESS = False  # it carries its coefficients from sample to sample: a new Controller per closed loop
#: The allowed value of each setting (config key ``controller.<field>``; ``adapt`` is a bool).
BOUNDS = {
    "iterations": Interval(1, 100, integer=True),  # Gauss-Newton steps per sample
    "every": Interval(1, 1e5, integer=True),  # re-plan every this many samples
    "damping": Interval(0.0, 1e3),  # relative damping of the pseudo-inverses
    "tracking_weight": Interval(0.0, 1.0),  # the tracking task's share of its step
    "trust_radius": Interval(1e-3, 1e3),  # |dlambda| <= trust_radius max(|lambda|, 1)
    "tail_samples": Interval(0, 1e5, integer=True),  # the held-torque tail
    "max_steps": Interval(1, 1e7, integer=True),  # steps of each of its simulations
    "adapt_gain": Interval(0.0, 1.0, lo_open=True),  # the estimator's step share
}


@dataclass(frozen=True)
class Settings:
    """The re-planning budget and step (module docstring)."""

    iterations: int = 1  # Gauss-Newton steps per re-planning (each one prediction with J)
    every: int = 1  # re-plan every this many samples
    damping: float = 1e-6
    tracking_weight: float = 0.0  # 0: the terminal task only (the default: docs/tracking.md)
    trust_radius: float = 1.0
    tail_samples: int = 4  # the last samples re-plan the held torques themselves (0: never)
    max_steps: int = 5000  # integrator steps of each of the controller's simulations: its work bound
    adapt: bool = False  # estimate the friction scale and the mass of the prediction model online
    adapt_gain: float = 0.5  # the share of each estimator step taken

    def __post_init__(self) -> None:
        check_fields("controller", self, BOUNDS)
        require(
            isinstance(self.adapt, bool), "controller.adapt", f"must be true or false, got {self.adapt!r}"
        )


def damped_pinv(j: np.ndarray, damping: float) -> np.ndarray:
    """J^T (J J^T + mu I)^-1 with mu = damping trace(J J^T) / rows."""
    g = j @ j.T
    mu = damping * np.trace(g) / g.shape[0]
    return j.T @ np.linalg.solve(g + mu * np.eye(g.shape[0]), np.eye(g.shape[0]))


def task_priority_step(e1, j1, e2, j2, settings: Settings) -> np.ndarray:
    """d1 + w N1 (J2 N1)^+ (-(e2 + J2 d1)) (module docstring)."""
    j1_pinv = damped_pinv(j1, settings.damping)
    step = -j1_pinv @ e1
    if settings.tracking_weight > 0 and e2.size:
        null = np.eye(j1.shape[1]) - j1_pinv @ j1
        m = j2 @ null
        step = step + settings.tracking_weight * null @ (damped_pinv(m, settings.damping) @ -(e2 + j2 @ step))
    return step


ADAPT_REGULARISATION = 1e-6  # (m/s)^2: keeps the estimator still where slip carries no information
ADAPT_MAX_STEP = 0.2  # an estimate changes by at most this share per sample


def speeds(x: np.ndarray) -> np.ndarray:
    """|(x_dot, y_dot)|, l theta_dot, r phi_dot_1, r phi_dot_2: what the estimator fits.

    They are measured without noise and do not depend on the heading, so the pose noise of the
    measured start state does not bias the fit (the world-frame velocities would turn with it)."""
    return np.array([np.hypot(x[5], x[6]), x[7], x[8], x[9]])


#: The (kappa, mass factor) estimates stay in [low, high]: Table 2's peak frictions span a factor of 27.
ESTIMATE_RANGE = (np.array([0.02, 0.3]), np.array([20.0, 3.0]))


class Controller:
    def __init__(self, reference: SampledReference, settings: Settings = Settings()) -> None:
        self.reference, self.settings = reference, settings
        problem = reference.problem
        self.basis, self.model = problem.basis, problem.model
        self.p = self.model.pack()
        self.c = output_matrix(self.p)
        self.lam = reference.lam.copy()
        self.y_ref = reference.x @ self.c.T  # (N + 1, 3)
        self.failures = 0  # its simulations that failed (the coefficients are then kept): stored per run
        self.applied = np.zeros((reference.n_samples, 2))  # the torques returned so far
        self._hold = self.basis.mean_rows(reference.t[:-1], reference.t[1:])  # (N, 2p + 1)
        self.held: np.ndarray | None = None  # (remaining, 2): the tail's held torques, once in the tail
        self.nominal = problem.model
        self.obstacles = obstacle_task(problem.task)  # the plan's discs (None: none)
        self.limit = problem.model.robot.torque_limit  # what its steps keep |u_i| within
        self.torque_offset = np.zeros((reference.n_samples, 2))  # added to its held torques by its caller
        # the controller's own simulations: the plan's tolerances and integrator, a step budget, no
        # fallback (a simulation that fails is skipped: the coefficients are kept, ``failures`` counts it)
        self.options = dataclasses.replace(reference.options, max_steps=settings.max_steps, fallback=None)
        self._p_nominal = self.p
        self.estimate = np.ones(2)  # (kappa, the mass factor) of the prediction model
        s = self.nominal.surface  # kappa c1 and kappa c3 stay inside the limits of a surface
        largest = 0.99 * min(
            LIMITS["surface.c1"].hi / s.c1, LIMITS["surface.c3"].hi / s.c3 if s.c3 else np.inf
        )
        self.estimate_max = np.minimum(ESTIMATE_RANGE[1], [largest, np.inf])
        self.measured: dict[int, np.ndarray] = {}  # sample -> the state measured there

    def _adapted(self, theta: np.ndarray) -> np.ndarray:
        """The nominal model's parameters with mu(s) scaled by theta[0] and the mass by theta[1]."""
        return with_friction_and_mass(self._p_nominal, theta[0], theta[1], self.nominal.wheel_load is None)

    def adapt(self, j: int) -> None:
        """One damped Gauss-Newton step on (friction scale, mass factor) from the last interval's velocities.

        The residual is :func:`speeds` of the state measured at t_j minus those of the prediction from
        the state measured at t_j-1 under the torque applied then; its sensitivity to each parameter
        is a forward difference (one more held step each).  The step is at most ``ADAPT_MAX_STEP``
        of each estimate."""
        if j - 1 not in self.measured:
            return
        ref, theta = self.reference, self.estimate
        x0, u = self.measured[j - 1], self.applied[j - 1]
        here = held_step(self.model, u, x0, ref.sample_period, options=self.options, p=self.p)
        columns = []
        for i in range(2):
            delta = np.zeros(2)
            delta[i] = 1e-4 * theta[i]
            there = held_step(
                self.model, u, x0, ref.sample_period, options=self.options, p=self._adapted(theta + delta)
            )
            if not (here.success and there.success):
                return
            columns.append((speeds(there.x) - speeds(here.x)) / delta[i])
        s = np.array(columns).T  # (4, 2)
        residual = speeds(self.measured[j]) - speeds(here.x)
        step = self.settings.adapt_gain * np.linalg.solve(
            s.T @ s + ADAPT_REGULARISATION * np.eye(2), s.T @ residual
        )
        step = np.clip(step, -ADAPT_MAX_STEP * theta, ADAPT_MAX_STEP * theta)
        self.estimate = np.clip(theta + step, ESTIMATE_RANGE[0], self.estimate_max)
        self.p = self._adapted(self.estimate)  # self.model stays the nominal: p is what the kernels read

    def replan(self, j: int, x_measured: np.ndarray, k: int | None = None) -> None:
        """``iterations`` steps on lambda from the state measured at sample j, for the torques from
        sample k on (None: j) (module docstring)."""
        k = j if k is None else k
        ref, problem = self.reference, self.reference.problem
        times = ref.t[j:]
        for _ in range(self.settings.iterations):
            pred = predict(
                self.model, self.basis, self.lam, x_measured, times, options=self.options, p=self.p
            )
            if not pred.success:
                self.failures += 1
                return
            y = pred.x @ self.c.T
            cj = np.einsum("ij,njs->nis", self.c, pred.J)
            e1, j1 = y[-1] - problem.target, cj[-1]
            e2 = (y[1:-1] - self.y_ref[j + 1 : -1]).ravel()
            j2 = cj[1:-1].reshape(-1, self.basis.n_params)
            step = self._trusted(task_priority_step(e1, j1, e2, j2, self.settings), self.lam)
            if self.past_limit(k, self.lam + step):
                step = self._trusted(self._limited(k, j1, e1), self.lam)
            if self.obstacles is not None:
                extra = self._clearing_step(pred, j1, step)
                if not self.past_limit(k, self.lam + step + extra) or self.past_limit(k, self.lam + step):
                    step = step + extra
                else:  # the discs' step would pass the limit: a QP keeps both, the discs' clearances first
                    step = self._trusted(self._limited(k, j1, e1, self._clearances(pred)), self.lam)
            self.lam = self.lam + step

    def past_limit(self, k: int, lam: np.ndarray) -> bool:
        """The held torques of ``lam`` from sample k on pass the limit (with the caller's offset)."""
        return limits.past_limit(self._hold[k:], self.torque_offset[k:], lam, self.limit)

    def _limited(self, j: int, j1: np.ndarray, e1: np.ndarray, floor=None) -> np.ndarray:
        """The damped terminal step with the held torques from sample j on within the limit (and the
        linearised clearances ``floor`` kept: :func:`~slipplan.tracking.limits.clearance_rows`)."""
        g = j1 @ j1.T
        mu = self.settings.damping * np.trace(g) / g.shape[0]
        rows, offset = limits.held_rows(self._hold[j:]), self.torque_offset[j:].T.ravel()
        return limits.limited_step(j1, e1, mu, self.lam, rows, offset, self.limit, floor)

    def _clearances(self, pred):
        """The discs' clearances at the predicted samples after the measured one, as QP rows."""
        aim = self.obstacles.margin + AIM_OFFSET
        return limits.clearance_rows(pred.x[1:, :2], pred.J[1:, :2, :], self.obstacles.obstacles, aim)

    def _clearing_step(self, pred, j1: np.ndarray, step: np.ndarray) -> np.ndarray:
        """The obstacle task's step in the null space of the terminal task, to first order clearing
        what remains of 1K after ``step`` (module docstring); the predicted samples after the
        measured one (the step cannot move that one)."""
        discs, weights = self.obstacles, np.full(len(pred.x) - 1, self.reference.sample_period)
        value, row = penalty(pred.x[1:, :2], pred.J[1:, :2, :], discs.obstacles, discs.margin, weights)
        null = np.eye(j1.shape[1]) - damped_pinv(j1, self.settings.damping) @ j1
        return clearing_step(value, row, null, step)

    def _trusted(self, step: np.ndarray, current: np.ndarray) -> np.ndarray:
        """``step`` shortened to at most trust_radius max(|current|, 1)."""
        limit = self.settings.trust_radius * max(np.linalg.norm(current), 1.0)
        norm = np.linalg.norm(step)
        return step if norm <= limit else step * (limit / norm)

    def replan_tail(self, k: int, j: int, x_measured: np.ndarray) -> None:
        """``iterations`` Gauss-Newton steps on the held torques of samples k..N-1 (module docstring)."""
        ref, problem, n = self.reference, self.reference.problem, self.reference.n_samples
        for _ in range(self.settings.iterations):
            x, a, b = x_measured, [], []
            for i in range(j, n):  # from the measurement: the late samples' torques were applied
                u = self.held[i - k] if i >= k else self.applied[i]
                step = held_step(
                    self.model, u, x, ref.sample_period, linearise=True, options=self.options, p=self.p
                )
                if not step.success:
                    self.failures += 1
                    return
                x = step.x
                a.append(step.A)
                b.append(step.B)
            g = endpoint_jacobian(np.array(a), np.array(b), self.c)[:, 2 * (k - j) :]
            e1 = self.c @ x - problem.target
            step = self._trusted(damped_pinv(g, self.settings.damping) @ e1, self.held.ravel())
            if np.max(np.abs(self.held.ravel() - step)) > self.limit:
                gg = g @ g.T
                mu = self.settings.damping * np.trace(gg) / gg.shape[0]
                bounded = limits.limited_tail_step(g, e1, mu, self.held, self.limit)
                step = self._trusted(bounded, self.held.ravel())
            self.held = self.held - step.reshape(-1, 2)

    def control(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        n = self.reference.n_samples
        self.measured[j] = x_measured
        if self.settings.adapt:
            self.adapt(j)
        if k >= n - self.settings.tail_samples:
            if self.held is None:  # entering the tail: lambda's held torques
                coefficients = self.lam.reshape(self.basis.n_inputs, self.basis.n_per_input)
                self.held = self._hold[k:] @ coefficients.T
            self.held = self.held[-(n - k) :]  # the samples already applied drop out
            if k % self.settings.every == 0:
                self.replan_tail(k, j, x_measured)
            u = self.held[0]
        else:
            if k % self.settings.every == 0:
                self.replan(j, x_measured, k)
            coefficients = self.lam.reshape(self.basis.n_inputs, self.basis.n_per_input)
            u = coefficients @ self._hold[k]
        self.applied[k] = u
        return u
