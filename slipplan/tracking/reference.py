"""The plan on the sample grid: held torques, the nominal sampled trajectory and its linearisation.

With t_k = k Ts (k = 0..N, N Ts = T), the reference is the torque sequence u_k held over
[t_k, t_k+1), the nominal model's states x_k at the samples under it, and the exact
linearisation of each interval, x_k+1 = F(x_k, u_k) ~ A_k dx + B_k du
(:func:`slipplan.simulation.sampled.held_step`).  The hold rule (:data:`HOLDS`) says how the
plan's continuous torque becomes u_k; "corrected" also makes the sampled trajectory meet the
target: Gauss-Newton on the 2N held torques with the end-point Jacobian
G = C [Phi(N, k+1) B_k]_k (the sampled twin of Eq. 45) and the least-norm step -G^+ e.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np

from slipplan.model.dynamics import N_STATE, output, output_matrix
from slipplan.planning.problem import PlanningProblem
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.sampled import held_step
from slipplan.tracking.options import HOLDS
from slipplan.validation import InvalidValue

LINEARISED_FALLBACK = "LSODA"  # the fallback of the linearised passes (:func:`_along`)
MAX_CORRECTIONS = 10  # Gauss-Newton steps of the "corrected" hold (each one pass along the grid)


@dataclass(frozen=True, eq=False)
class SampledReference:
    """The reference every controller of a closed loop shares (compared by identity)."""

    problem: PlanningProblem  # the plan's problem: the nominal model, x0, target, basis
    lam: np.ndarray  # the plan's Fourier coefficients
    hold: str
    t: np.ndarray  # (N + 1,) sample times t_k = k Ts, t_N = T: the grid holds the sample period
    u: np.ndarray  # (N, 2) the held torques
    x: np.ndarray  # (N + 1, 10) the nominal states at the samples under u (the plant's integration)
    A: np.ndarray  # (N, 10, 10) d x_k+1 / d x_k along the reference
    B: np.ndarray  # (N, 10, 2) d x_k+1 / d u_k
    terminal_error: float  # |y(T) - y_d| of the sampled nominal trajectory
    corrections: int  # Gauss-Newton steps taken by the "corrected" hold
    options: IntegratorOptions
    #: the peak friction of the surface the task's first plan was made for (a later trial's reference,
    #: re-planned on an identified model: :mod:`slipplan.tracking.trials`); None: problem.model's
    believed_peak: float | None = None

    @property
    def n_samples(self) -> int:
        return self.u.shape[0]

    @property
    def sample_period(self) -> float:
        """Ts = t_1 (exactly the ``tracking.sample_period`` the grid was built from)."""
        return float(self.t[1])

    @property
    def planned_peak(self) -> float:
        """The peak friction there is reason to believe the ground has: :attr:`believed_peak`, or the
        peak of the surface the plan was made on."""
        return self.problem.model.surface.peak_friction if self.believed_peak is None else self.believed_peak


def sample_count(horizon: float, sample_period: float) -> int:
    """N = T / Ts, or :class:`InvalidValue` if Ts does not divide T."""
    n = round(horizon / sample_period)
    if n < 1 or abs(n * sample_period - horizon) > 1e-9 * horizon:
        raise InvalidValue(
            f"tracking.sample_period: must divide the plan's T = {horizon:g} s, got {sample_period:g}"
        )
    return n


def held_torques(problem: PlanningProblem, lam: np.ndarray, t: np.ndarray, hold: str) -> np.ndarray:
    """u_k of the "left" or "mean" hold on the grid ``t`` (N + 1 times), shape (N, 2)."""
    basis = problem.basis
    coefficients = lam.reshape(basis.n_inputs, basis.n_per_input).T
    if hold == "left":
        return basis.rows(t[:-1]) @ coefficients
    return basis.mean_rows(t[:-1], t[1:]) @ coefficients


def _along(problem: PlanningProblem, u: np.ndarray, ts: float, options: IntegratorOptions):
    """The nominal states at the samples under ``u`` and each interval's A_k, B_k.

    A failed linearised step falls back on :data:`LINEARISED_FALLBACK` (where the options have a
    fallback at all): from rest the variational equation fails in BDF, and LSODA takes 12 ms where
    Radau takes 0.45 s, agreeing with it to 2e-9.  The states the reference stores are the plain
    pass's (:func:`_plain`), with the options' own fallback."""
    if options.fallback is not None:
        options = dataclasses.replace(options, fallback=LINEARISED_FALLBACK)
    p = problem.model.pack()
    n = u.shape[0]
    x = np.empty((n + 1, N_STATE))
    a, b = np.empty((n, N_STATE, N_STATE)), np.empty((n, N_STATE, 2))
    x[0] = problem.x0
    for k in range(n):
        step = held_step(problem.model, u[k], x[k], ts, linearise=True, options=options, p=p)
        if not step.success:
            raise RuntimeError(f"the nominal sampled reference failed at t = {k * ts:g} s: {step.message}")
        x[k + 1], a[k], b[k] = step.x, step.A, step.B
    return x, a, b


def _plain(problem: PlanningProblem, u: np.ndarray, ts: float, options: IntegratorOptions) -> np.ndarray:
    """The nominal states at the samples under ``u``, integrated without the variational equation.

    A closed loop's plant integrates the state alone; the linearised pass's states differ from it at
    the integration tolerance, so the reference stores these, and the nominal noise-free loop
    reproduces them bit for bit."""
    p = problem.model.pack()
    x = np.empty((u.shape[0] + 1, N_STATE))
    x[0] = problem.x0
    for k in range(u.shape[0]):
        step = held_step(problem.model, u[k], x[k], ts, options=options, p=p)
        if not step.success:
            raise RuntimeError(f"the nominal sampled reference failed at t = {k * ts:g} s: {step.message}")
        x[k + 1] = step.x
    return x


def held_error(problem: PlanningProblem, lam: np.ndarray, sample_period: float, hold: str,
               options: IntegratorOptions = IntegratorOptions()) -> float:  # fmt: skip
    """|y(T) - y_d| of the nominal model under the "left" or "mean" held torques (no linearisation):
    what the zero-order hold alone does to the plan."""
    t = np.arange(sample_count(problem.basis.horizon, sample_period) + 1) * sample_period
    x = _plain(problem, held_torques(problem, problem.basis.check(lam), t, hold), sample_period, options)
    return float(np.linalg.norm(output(x[-1], problem.model.pack()) - problem.target))


def endpoint_jacobian(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """G = d y(T) / d (u_0, ..., u_N-1) = [C Phi(N, k+1) B_k]_k, shape (3, 2N)."""
    n = a.shape[0]
    g = np.empty((c.shape[0], 2 * n))
    m = c.copy()
    for k in range(n - 1, -1, -1):
        g[:, 2 * k : 2 * k + 2] = m @ b[k]
        m = m @ a[k]
    return g


def sample_plan(
    problem: PlanningProblem,
    lam: np.ndarray,
    sample_period: float,
    hold: str = "corrected",
    *,
    tol: float = 1e-4,
    options: IntegratorOptions = IntegratorOptions(),
) -> SampledReference:
    """The plan ``lam`` of ``problem`` on the grid of period ``sample_period`` (module docstring)."""
    if hold not in HOLDS:
        raise InvalidValue(f"tracking.hold: must be one of {HOLDS}, got {hold!r}")
    lam = problem.basis.check(lam)
    n = sample_count(problem.basis.horizon, sample_period)
    t = np.arange(n + 1) * sample_period
    u = held_torques(problem, lam, t, "left" if hold == "left" else "mean")
    p = problem.model.pack()
    c = output_matrix(p)
    corrections = 0
    while True:
        x, a, b = _along(problem, u, sample_period, options)
        e = output(x[-1], p) - problem.target
        if hold != "corrected" or np.linalg.norm(e) < tol or corrections == MAX_CORRECTIONS:
            break
        u = u - (np.linalg.pinv(endpoint_jacobian(a, b, c)) @ e).reshape(n, 2)
        corrections += 1
    x = _plain(problem, u, sample_period, options)  # the states exactly as the plant integrates them
    e = output(x[-1], p) - problem.target
    return SampledReference(problem, lam, hold, t, u, x, a, b, float(np.linalg.norm(e)), corrections, options)


def hold_offset(reference: SampledReference) -> np.ndarray:
    """(N, 2): the reference's held torques minus the interval means of its plan's u(t): what the
    hold adds so that the sampled motion meets the target.  nmpc's torque (the mean of its
    coefficients' u(t)) plus it is the reference's own torque where nmpc keeps the plan."""
    basis = reference.problem.basis
    coefficients = reference.lam.reshape(basis.n_inputs, basis.n_per_input)
    means = basis.mean_rows(reference.t[:-1], reference.t[1:]) @ coefficients.T
    return reference.u - means
