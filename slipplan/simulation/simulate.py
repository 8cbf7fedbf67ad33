"""Simulation of the switched system with its variational equation (Eqs. 9, 11, 45).

The integrator is a backend of :mod:`slipplan.simulation.integrators` (``options.method``):
``BDF`` (the default), whose whole loop is compiled, or ``LSODA`` and ``Radau``
from scipy, which call the compiled right-hand side once per evaluation.
``options.fallback`` is tried when the primary method fails, and the planner logs it.
This module holds what every backend shares: the tolerances, the output grid,
switch location and the result.

Every integration has a work budget (``max_steps``) and a wall-clock budget
(``max_simulation_s``; checked between the switch refinements and at every Radau
call; inside one BDF or LSODA call only the step budget applies; None: no time budget).  Nothing here
raises on an integration failure: the result's ``status`` (a
:class:`SimulationStatus`) and ``message`` say what happened.  Invalid input
(a NaN in lambda or x0, a wrong shape) raises :class:`~slipplan.validation.InvalidValue`.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import N_STATE, wheel_slips
from slipplan.model.params import SlipModel
from slipplan.simulation.augmented import INTEGRAL_NAMES, N_INTEGRALS, augmented_size
from slipplan.simulation.integrators import METHODS as BACKENDS
from slipplan.simulation.integrators.base import Attempt, SimulationStatus, System
from slipplan.simulation.options import METHODS, SENSITIVITY_ATOL_RATIO, IntegratorOptions
from slipplan.simulation.switches import Switch, refine_switches
from slipplan.validation import InvalidValue


@dataclass
class SimulationResult:
    """What one simulation returns; arrays are sampled at ``t``."""

    t: np.ndarray  # (n,)
    x: np.ndarray  # (n, 10)
    u: np.ndarray  # (n, 2)
    s_long: np.ndarray  # (n, 2) s_L of wheels 1, 2
    s_lat: np.ndarray  # (n, 2) s_S
    driving: np.ndarray  # (n, 2) bool, True where the wheel drives
    switches: list[Switch]
    jacobian: np.ndarray | None  # J(T), (10, s)
    slip_jacobian: np.ndarray | None  # int dH/dx J dt, (s,)
    integrals: dict[str, float]  # the four integrals of Table 3 over [0, T]
    running_integrals: np.ndarray  # (n, 4): the same integrals over [0, t] at each sample
    status: SimulationStatus
    message: str
    method: str  # the method that produced the result
    fallback_from: str | None  # the primary method's failure message, if the fallback was used
    n_steps: int
    n_rhs: int
    n_jac: int
    wall_s: float
    step_x: np.ndarray | None = None  # (t, x) at the start and every accepted step, (n, 11); BDF only
    sensitivities: np.ndarray | None = None  # J(t) at each sample t, (n, 10, s); with ``samples`` only

    @property
    def success(self) -> bool:
        return self.status is SimulationStatus.success

    @property
    def x_final(self) -> np.ndarray:
        return self.x[-1]


def _atol_vector(n_sens: int, opts: IntegratorOptions) -> np.ndarray:
    atol = np.full(augmented_size(n_sens), opts.atol)
    q = N_STATE + N_STATE * n_sens
    atol[N_STATE:q] = SENSITIVITY_ATOL_RATIO * opts.atol
    atol[q + N_INTEGRALS :] = SENSITIVITY_ATOL_RATIO * opts.atol
    return atol


def checked_state(x0) -> np.ndarray:
    """``x0`` as 10 finite floats, or :class:`InvalidValue`."""
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (N_STATE,) or not np.all(np.isfinite(x0)):
        raise InvalidValue(f"x0: must be 10 finite numbers, got {x0.tolist()}")
    return x0


def make_system(p, lam, order, omega, n_sens, z0, options: IntegratorOptions, deadline=None) -> System:
    """The augmented system with the options' tolerances and budgets; the time budget starts now and
    ends at the earlier of ``options.max_simulation_s`` and ``deadline`` (a time.perf_counter() value)."""
    limit = math.inf if options.max_simulation_s is None else time.perf_counter() + options.max_simulation_s
    limit = limit if deadline is None else min(limit, deadline)
    return System(p, lam, order, omega, n_sens, z0, options.rtol, _atol_vector(n_sens, options),
                  options.max_steps, limit)  # fmt: skip


def with_fallback(integrate, method: str, fallback: str | None, system: System, t_grid: np.ndarray):
    """``integrate(method, system, t_grid)``, and with ``fallback`` if that fails.

    Returns the attempt, the method that produced it and the primary's failure message (or None)."""
    attempt = integrate(method, system, t_grid)
    if attempt.status is SimulationStatus.success or not fallback or fallback == method:
        return attempt, method, None
    first = attempt.message
    attempt = integrate(fallback, system, t_grid)
    attempt.message = f"{first}; fell back to {attempt.message}"
    return attempt, fallback, first


def simulate(
    model: SlipModel,
    basis: FourierBasis,
    lam: np.ndarray,
    x0: np.ndarray,
    *,
    n_output: int = 0,
    sensitivity: bool = True,
    options: IntegratorOptions = IntegratorOptions(),
    method: str | None = None,
    deadline: float | None = None,
    samples: int = 0,
) -> SimulationResult:
    """Simulate x from x0 over [0, T] under u = Ps lambda, with J(t) if ``sensitivity``.

    Parameters
    ----------
    n_output : int
        0 returns only t = 0 and T (what the planner needs).  Otherwise a uniform
        grid of ``n_output`` points (plus a geometric grid over the start-up
        transient) and every braking/driving switch time.
    method : {"BDF", "LSODA", "Radau"}, optional
        The primary method instead of ``options.method``; on failure ``options.fallback`` is tried.
    deadline : float, optional
        A time.perf_counter() value; the budget is the earlier of it and ``options.max_simulation_s``.
    samples : int
        With ``n_output=0`` and a value > 2: x(t) and J(t) (``sensitivities``) on a uniform grid of
        that many points, interpolated by the integrator (its steps are those of the two-point
        grid), without switch location: what the path tasks integrate (:mod:`slipplan.planning.obstacles`).
    """
    lam = basis.check(lam)
    x0 = checked_state(x0)
    method = options.integrator if method is None else method
    if method not in METHODS:
        raise InvalidValue(f"method: must be one of {METHODS}, got {method!r}")
    n_sens = basis.n_params if sensitivity else 0
    z0 = np.zeros(augmented_size(n_sens))
    z0[:N_STATE] = x0
    start = time.perf_counter()
    system = make_system(model.pack(), lam, basis.order, basis.omega, n_sens, z0, options, deadline)
    dense = n_output > 0
    t_grid = _output_grid(basis.horizon, n_output) if dense else np.array([0.0, basis.horizon])
    if not dense and samples > 2:
        t_grid = np.linspace(0.0, basis.horizon, samples)
    integrate = _integrate if dense or t_grid.size == 2 else _integrate_samples
    attempt, used, fallback_from = with_fallback(integrate, method, options.fallback, system, t_grid)
    wall = time.perf_counter() - start
    return _result(basis, lam, system, attempt, n_sens, used, fallback_from, wall, integrate is _integrate)


def _integrate_samples(method: str, system: System, t_grid: np.ndarray) -> Attempt:
    """One backend over the grid, without switch location."""
    return BACKENDS[method].integrate(system, system.z0, t_grid)


def _integrate(method: str, system: System, t_grid: np.ndarray) -> Attempt:
    """One backend over the grid; a dense grid also gets its switches (by the backend, or refined)."""
    backend = BACKENDS[method]
    dense = t_grid.size > 2
    if dense and backend.LOCATES_SWITCHES:
        return backend.integrate_with_switches(system, system.z0, t_grid)
    attempt = backend.integrate(system, system.z0, t_grid)
    if attempt.status is SimulationStatus.success and dense:
        return refine_switches(backend.integrate, system, attempt)
    return attempt


START_UP_SAMPLES = 40  # geometric samples on [1e-9 s, 1e-2 T]: the start-up transient is microseconds long


def _output_grid(horizon: float, n_output: int) -> np.ndarray:
    start_up = np.geomspace(1e-9, 1e-2 * horizon, START_UP_SAMPLES)
    return np.union1d(np.linspace(0.0, horizon, n_output), start_up)


def _result(basis, lam, system, attempt, n_sens, method, fallback_from, wall, slips=True) -> SimulationResult:
    ok = attempt.status is SimulationStatus.success
    t, z = attempt.t, attempt.z
    xs = z[:, :N_STATE]
    n = t.size
    s_long = np.full((n, 2), np.nan)
    s_lat = np.full((n, 2), np.nan)
    driving = np.zeros((n, 2), dtype=bool)
    q = N_STATE + N_STATE * n_sens
    sampled = n_sens and ok and n > 2
    along = z[:, N_STATE:q].reshape(n, n_sens, N_STATE).transpose(0, 2, 1) if sampled else None
    for j in range(n if ok and slips else 0):  # a simulation with ``samples`` does not need its slips
        s_long[j], s_lat[j], _, driving[j] = wheel_slips(xs[j], system.p)
    running = z[:, q : q + N_INTEGRALS] if ok else np.full((n, N_INTEGRALS), np.nan)
    values = running[-1]
    integrals = dict(zip(INTEGRAL_NAMES, map(float, values), strict=True))
    jac = z[-1, N_STATE:q].reshape(n_sens, N_STATE).T.copy() if n_sens and ok else None
    slip_jac = z[-1, q + N_INTEGRALS :].copy() if n_sens and ok else None
    return SimulationResult(
        t=t,
        x=xs,
        u=basis.controls(t, lam),
        s_long=s_long,
        s_lat=s_lat,
        driving=driving,
        switches=[Switch(*switch) for switch in attempt.switches],
        jacobian=jac,
        slip_jacobian=slip_jac,
        integrals=integrals,
        running_integrals=running,
        status=attempt.status,
        message=attempt.message.strip(),
        method=method,
        fallback_from=fallback_from,
        n_steps=attempt.stats[0],
        n_rhs=attempt.stats[1],
        n_jac=attempt.stats[2],
        wall_s=wall,
        step_x=attempt.step_x,
        sensitivities=along,
    )
