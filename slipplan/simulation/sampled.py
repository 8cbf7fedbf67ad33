"""Simulations of a sampled loop: one sample interval under a held torque, and a prediction.

A digital controller holds its torque u_k over [t_k, t_k + Ts) (zero-order hold).
:func:`held_step` integrates the switched system over one such interval with the same
integrator, tolerances and fallback as planning, and can return the interval's exact
linearisation along its own trajectory,

    A_k = d x(t_k + Ts) / d x(t_k)   (the state transition matrix, 10 x 10),
    B_k = d x(t_k + Ts) / d u_k      (10 x 2),

from the variational equation (Eq. 45 with a constant basis, plus ten unforced columns
started at the identity).  :func:`predict` integrates the Fourier control u = Ps(t) lambda from
a state at time t0 > 0 to T and returns x and J = dx/dlambda at given times: the prediction of a
receding-horizon planner.  The dynamics are autonomous, so only u(t) depends on absolute time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import N_STATE
from slipplan.model.params import SlipModel
from slipplan.simulation.augmented import INTEGRAL_NAMES, N_INTEGRALS, augmented_size
from slipplan.simulation.integrators import METHODS as BACKENDS
from slipplan.simulation.integrators.base import Attempt, SimulationStatus, System
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.simulate import checked_state, make_system, with_fallback
from slipplan.validation import InvalidValue

N_INPUTS = 2


@dataclass
class HeldStep:
    """One sample interval: the end state, its linearisation (if asked for) and the integrals."""

    x: np.ndarray  # (10,) at t_k + Ts
    A: np.ndarray | None  # (10, 10)
    B: np.ndarray | None  # (10, 2)
    integrals: dict[str, float]  # Table 3's four integrals over the interval
    status: SimulationStatus
    message: str

    @property
    def success(self) -> bool:
        return self.status is SimulationStatus.success


@dataclass
class Prediction:
    """x and J = dx/dlambda at each requested time (J = 0 at the first, the start)."""

    t: np.ndarray  # (n,)
    x: np.ndarray  # (n, 10)
    J: np.ndarray | None  # (n, 10, s)
    status: SimulationStatus
    message: str

    @property
    def success(self) -> bool:
        return self.status is SimulationStatus.success


def _plain(method: str, system: System, t_grid: np.ndarray) -> Attempt:
    """One backend over ``t_grid``; switches are not located: a sampled loop needs the samples only."""
    return BACKENDS[method].integrate(system, system.z0, t_grid)


def _run(system: System, t_grid: np.ndarray, options: IntegratorOptions) -> Attempt:
    """The primary backend over ``t_grid``, and the fallback if it fails (as :func:`simulate`)."""
    return with_fallback(_plain, options.integrator, options.fallback, system, t_grid)[0]


def held_step(
    model: SlipModel,
    u: np.ndarray,
    x0: np.ndarray,
    duration: float,
    *,
    linearise: bool = False,
    options: IntegratorOptions = IntegratorOptions(),
    p: np.ndarray | None = None,
) -> HeldStep:
    """x(t0 + duration) from x(t0) = x0 under the constant torque ``u``; with A_k, B_k if ``linearise``.

    ``p`` is ``model.pack()``, passed by a caller that steps the same model many times.
    """
    u = np.asarray(u, dtype=float)
    if u.shape != (N_INPUTS,) or not np.all(np.isfinite(u)):
        raise InvalidValue(f"u: must be 2 finite torques, got {u.tolist()}")
    x0 = checked_state(x0)
    n_sens = N_INPUTS + N_STATE if linearise else 0
    z0 = np.zeros(augmented_size(n_sens))
    z0[:N_STATE] = x0
    for i in range(N_STATE if linearise else 0):  # the unforced columns start at the identity
        z0[N_STATE * (1 + N_INPUTS + i) + i] = 1.0
    p = model.pack() if p is None else p
    # a constant basis (order 0): lambda = u, and its two sensitivity columns are d x / d u
    system = make_system(p, u, 0, 2.0 * math.pi / duration, n_sens, z0, options)
    attempt = _run(system, np.array([0.0, duration]), options)
    ok = attempt.status is SimulationStatus.success
    z = attempt.z[-1]
    q = N_STATE + N_STATE * n_sens
    integrals = dict(zip(INTEGRAL_NAMES, map(float, z[q : q + N_INTEGRALS]), strict=True))
    jac = z[N_STATE:q].reshape(n_sens, N_STATE).T if (linearise and ok) else None
    return HeldStep(
        x=z[:N_STATE].copy(),
        A=None if jac is None else jac[:, N_INPUTS:].copy(),
        B=None if jac is None else jac[:, :N_INPUTS].copy(),
        integrals=integrals,
        status=attempt.status,
        message=attempt.message.strip(),
    )


def predict(
    model: SlipModel,
    basis: FourierBasis,
    lam: np.ndarray,
    x0: np.ndarray,
    times: np.ndarray,
    *,
    sensitivity: bool = True,
    options: IntegratorOptions = IntegratorOptions(),
    p: np.ndarray | None = None,
) -> Prediction:
    """x(t_j) and J(t_j) = dx(t_j)/dlambda for t_j in ``times`` from x(times[0]) = x0 under u = Ps lambda."""
    lam = basis.check(lam)
    x0 = checked_state(x0)
    times = np.asarray(times, dtype=float)
    if times.ndim != 1 or times.size < 2 or np.any(np.diff(times) <= 0):
        raise InvalidValue(f"times: must be at least two increasing times, got {times.tolist()}")
    n_sens = basis.n_params if sensitivity else 0
    z0 = np.zeros(augmented_size(n_sens))
    z0[:N_STATE] = x0
    p = model.pack() if p is None else p
    system = make_system(p, lam, basis.order, basis.omega, n_sens, z0, options)
    attempt = _run(system, times, options)
    ok = attempt.status is SimulationStatus.success
    q = N_STATE + N_STATE * n_sens
    jac = None
    if sensitivity and ok:
        jac = attempt.z[:, N_STATE:q].reshape(times.size, n_sens, N_STATE).transpose(0, 2, 1).copy()
    return Prediction(times, attempt.z[:, :N_STATE].copy(), jac, attempt.status, attempt.message.strip())
