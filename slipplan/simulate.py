"""Simulation of the switched system with its variational equation (Eqs. 9, 11, 45).

The integrator is LSODA (ODEPACK, through :func:`scipy.integrate.odeint`) with a
compiled right-hand side and a banded, compiled Jacobian; Radau
(:func:`scipy.integrate.solve_ivp`) is the fallback, which the planner logs.
LSODA starts in its non-stiff Adams mode, and inside the stiff start-up
transient its switch to BDF can fail: it then stalls at t < 0.1 s for its whole
step budget (issue 8).  Which first steps lead there depends on lambda and the
output grid, so two measures keep it out: the sensitivities get their own
absolute tolerance (``SENSITIVITY_ATOL_RATIO``), and a stalled attempt is cut
short and repeated from the next of ``FIRST_STEPS`` (a fixed sequence, so the
results stay deterministic); only after the last does the fallback run.

Every integration has a work budget (``max_steps``) and a wall-clock budget
(``max_wall_s``; checked between the switch refinements and at every Radau
call).  Nothing here raises on an integration failure: the result's ``status``
(a :class:`SimulationStatus`) and ``message`` say what happened.  Invalid input
(a NaN in lambda or x0, a wrong shape) raises :class:`~slipplan.validation.InvalidValue`.
"""

from __future__ import annotations

import enum
import time
import warnings
from dataclasses import dataclass

import numpy as np
from scipy.integrate import odeint, solve_ivp
from scipy.optimize import brentq

from slipplan.basis import FourierBasis
from slipplan.dynamics import N_STATE, switching_function, wheel_slips
from slipplan.model import SlipModel
from slipplan.sensitivity import (
    BAND,
    INTEGRAL_NAMES,
    N_INTEGRALS,
    augmented_jacobian_banded,
    augmented_jacobian_dense,
    augmented_rhs,
    augmented_size,
)
from slipplan.validation import InvalidValue, check

MODES = ("braking", "driving")
METHODS = ("LSODA", "Radau")
#: LSODA's first steps [s], tried in turn after a stall (0: LSODA's own guess, sized by the first output
#: time); each attempt but the last gets STALL_BUDGET of max_steps (a dense run needs < 5,000 steps).
FIRST_STEPS = {"sparse": (0.0, 1e-10, 1e-12), "dense": (1e-10, 0.0, 1e-12)}
STALL_BUDGET = 0.1
#: The sensitivity columns J and the slip task's gradient start at exactly 0; an absolute
#: tolerance of atol on them kept LSODA in its Adams mode for 200,000 steps inside the
#: start-up transient (issue 8's reproducer).  They are held to rtol and this multiple of atol.
SENSITIVITY_ATOL_RATIO = 100.0


class SimulationStatus(enum.Enum):
    """Outcome of one simulation; each value is its message."""

    success = "Integration successful."
    work_limit = "The integrator used its step budget; raise planner.max_steps or loosen planner.rtol."
    time_limit = "The integrator used its time budget; raise planner.max_simulation_s."
    failed = "The integrator failed (step size too small, or a non-finite state)."


@dataclass(frozen=True)
class IntegratorOptions:
    """Tolerances and budgets of the integrator.

    ``rtol`` applies to every component of the augmented state, ``atol`` to the
    state and the integrals and ``SENSITIVITY_ATOL_RATIO * atol`` to the
    sensitivities.  ``max_steps`` bounds the steps of one integration and
    ``max_wall_s`` its wall-clock time; ``fallback`` is tried when the primary
    method fails (None: no fallback).
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    max_steps: int = 200_000
    max_wall_s: float = 20.0
    fallback: str | None = "Radau"

    def __post_init__(self) -> None:
        check("planner.rtol", self.rtol)
        check("planner.atol", self.atol)
        check("planner.max_steps", self.max_steps)
        check("planner.max_simulation_s", self.max_wall_s)
        if self.fallback not in (None, *METHODS):
            raise InvalidValue(f"planner.fallback: must be one of {METHODS} or null, got {self.fallback!r}")


@dataclass(frozen=True)
class Switch:
    """A braking/driving switch of one wheel (Table 1)."""

    time: float
    wheel: int  # 1 = right, 2 = left (the paper's numbering)
    mode: str  # the new mode, "braking" or "driving"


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

    @property
    def success(self) -> bool:
        return self.status is SimulationStatus.success

    @property
    def x_final(self) -> np.ndarray:
        return self.x[-1]


@dataclass(frozen=True)
class _System:
    """The augmented system of one simulation and its budgets."""

    args: tuple  # (p, lam, order, omega, n_sens): the extra arguments of the compiled functions
    z0: np.ndarray
    atol: np.ndarray
    opts: IntegratorOptions
    deadline: float  # time.perf_counter() value

    @property
    def p(self) -> np.ndarray:
        return self.args[0]


@dataclass
class _Attempt:
    t: np.ndarray
    z: np.ndarray
    switches: list[Switch]
    status: SimulationStatus
    message: str
    stats: tuple[int, int, int] = (0, 0, 0)  # steps, rhs calls, Jacobian calls


class _BudgetExceeded(Exception):
    def __init__(self, status: SimulationStatus) -> None:
        self.status = status


def _atol_vector(n_sens: int, opts: IntegratorOptions) -> np.ndarray:
    atol = np.full(augmented_size(n_sens), opts.atol)
    q = N_STATE + N_STATE * n_sens
    atol[N_STATE:q] = SENSITIVITY_ATOL_RATIO * opts.atol
    atol[q + N_INTEGRALS :] = SENSITIVITY_ATOL_RATIO * opts.atol
    return atol


def _lsoda(system, z0, t_out, first_step: float = 0.0, max_steps: int | None = None) -> _Attempt:
    """LSODA from ``z0`` at t_out[0] to every later t_out (first_step 0: LSODA's own guess)."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the outcome is read from infodict below
        z, info = odeint(
            augmented_rhs,
            z0,
            t_out,
            args=system.args,
            Dfun=augmented_jacobian_banded,
            ml=BAND,
            mu=BAND,
            rtol=system.opts.rtol,
            atol=system.atol,
            mxstep=max_steps or system.opts.max_steps,
            h0=first_step,
            full_output=True,
            tfirst=True,
        )
    stats = (int(info["nst"][-1]), int(info["nfe"][-1]), int(info["nje"][-1]))
    message = info["message"]
    if message.startswith("Excess work"):
        status = SimulationStatus.work_limit
    elif message == "Integration successful." and np.all(np.isfinite(z)):
        status = SimulationStatus.success
    else:
        status = SimulationStatus.failed
        message = message if message != "Integration successful." else "the state became non-finite"
    return _Attempt(t_out, z, [], status, f"LSODA: {message}", stats)


def _radau(system: _System, t_out: np.ndarray, dense: bool) -> _Attempt:
    """solve_ivp's Radau, with switch events on a dense grid; budgets checked at every call."""
    calls = [0]
    max_calls = 10 * system.opts.max_steps

    def rhs(t, z, *args):
        calls[0] += 1
        if calls[0] > max_calls:
            raise _BudgetExceeded(SimulationStatus.work_limit)
        if time.perf_counter() > system.deadline:
            raise _BudgetExceeded(SimulationStatus.time_limit)
        return augmented_rhs(t, z, *args)

    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            sol = solve_ivp(
                rhs,
                (t_out[0], t_out[-1]),
                system.z0,
                method="Radau",
                t_eval=t_out,
                args=system.args,
                rtol=system.opts.rtol,
                atol=system.atol,
                jac=augmented_jacobian_dense,
                events=_switch_events(system.p) if dense else None,
            )
    except _BudgetExceeded as stop:
        return _Attempt(t_out[:1], system.z0[None, :], [], stop.status, f"Radau: {stop.status.value}")
    stats = (0, int(sol.nfev), int(sol.njev))  # solve_ivp does not report its step count
    if sol.status != 0 or not np.all(np.isfinite(sol.y)):
        return _Attempt(t_out[:1], system.z0[None, :], [], SimulationStatus.failed, f"Radau: {sol.message}")
    if dense:
        return _Attempt(*_merge_events(sol), SimulationStatus.success, f"Radau: {sol.message}", stats)
    return _Attempt(sol.t, sol.y.T, [], SimulationStatus.success, f"Radau: {sol.message}", stats)


def _switch_events(p):
    """Event functions v_R u_f - v_We^2 of each wheel (Table 1), one per direction."""
    events = []
    for wheel in (0, 1):
        for direction in (1.0, -1.0):

            def g(t, z, *args, wheel=wheel):
                return switching_function(z[:N_STATE], p)[wheel]

            g.direction = direction
            events.append(g)
    return events


def simulate(
    model: SlipModel,
    basis: FourierBasis,
    lam: np.ndarray,
    x0: np.ndarray,
    *,
    n_output: int = 0,
    sensitivity: bool = True,
    options: IntegratorOptions = IntegratorOptions(),
    method: str = "LSODA",
    switch_location: str = "refine",
    deadline: float | None = None,
) -> SimulationResult:
    """Simulate x from x0 over [0, T] under u = Ps lambda, with J(t) if ``sensitivity``.

    Parameters
    ----------
    n_output : int
        0 returns only t = 0 and T (what the planner needs).  Otherwise a uniform
        grid of ``n_output`` points (plus a geometric grid over the start-up
        transient) and every braking/driving switch time.
    method : {"LSODA", "Radau"}
        The primary method; on failure ``options.fallback`` is tried.
    switch_location : {"refine", "events"}
        "refine": each change of mode between two samples is located by Brent's
        method on a local re-integration (a switch and its reversal inside one
        sample interval are not seen).  "events": Radau's event location at
        every step (sees every switch, about 5x slower).
    deadline : float, optional
        A time.perf_counter() value; the budget is the earlier of it and ``options.max_wall_s``.
    """
    lam = basis.check(lam)
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (N_STATE,) or not np.all(np.isfinite(x0)):
        raise InvalidValue(f"x0: must be 10 finite numbers, got {x0.tolist()}")
    dense = n_output > 0
    if method not in METHODS or switch_location not in ("refine", "events"):
        raise InvalidValue(f"method: must be one of {METHODS}, got {method!r} / {switch_location!r}")
    n_sens = basis.n_params if sensitivity else 0
    z0 = np.zeros(augmented_size(n_sens))
    z0[:N_STATE] = x0
    start = time.perf_counter()
    limit = start + options.max_wall_s
    system = _System(
        (model.pack(), lam, basis.order, basis.omega, n_sens),
        z0,
        _atol_vector(n_sens, options),
        options,
        limit if deadline is None else min(limit, deadline),
    )
    t_grid = _output_grid(basis.horizon, n_output) if dense else np.array([0.0, basis.horizon])
    if switch_location == "events" and dense:
        method = "Radau"
    attempt = _integrate(method, system, t_grid, dense)
    used, fallback_from = method, None
    fallback = options.fallback
    if attempt.status is not SimulationStatus.success and fallback and fallback != method:
        fallback_from, used = attempt.message, fallback
        attempt = _integrate(fallback, system, t_grid, dense)
        attempt.message = f"{fallback_from}; fell back to {attempt.message}"
    return _result(basis, lam, system, attempt, n_sens, used, fallback_from, time.perf_counter() - start)


def _integrate(method: str, system: _System, t_grid: np.ndarray, dense: bool) -> _Attempt:
    if method == "Radau":
        return _radau(system, t_grid, dense)
    steps = FIRST_STEPS["dense" if dense else "sparse"]
    for n, first_step in enumerate(steps):
        last = n == len(steps) - 1
        budget = None if last else max(1, int(STALL_BUDGET * system.opts.max_steps))
        attempt = _lsoda(system, system.z0, t_grid, first_step, budget)
        if attempt.status is not SimulationStatus.work_limit or last:
            break
    if n:
        attempt.message = (
            f"{attempt.message} (LSODA stalled {n}x; restarted with first step {first_step:g} s)"
        )
    if attempt.status is SimulationStatus.success and dense:
        return _refine_switches(system, attempt)
    return attempt


START_UP_SAMPLES = 40  # geometric samples on [1e-9 s, 1e-2 T]: the start-up transient is microseconds long


def _output_grid(horizon: float, n_output: int) -> np.ndarray:
    start_up = np.geomspace(1e-9, 1e-2 * horizon, START_UP_SAMPLES)
    return np.union1d(np.linspace(0.0, horizon, n_output), start_up)


def _refine_switches(system: _System, attempt: _Attempt) -> _Attempt:
    """Locate each mode change between samples by Brent's method on x(t), re-integrated locally.

    The bracket's ends are the two samples themselves, so their signs always
    differ; a failed local re-integration fails the whole simulation.
    """
    t_grid, z, p = attempt.t, attempt.z, system.p
    g = np.array([switching_function(z[j, :N_STATE], p) for j in range(z.shape[0])])
    drive = g > 0
    found = []
    for wheel in (0, 1):
        for j in np.flatnonzero(drive[1:, wheel] != drive[:-1, wheel]):
            t0, t1 = t_grid[j], t_grid[j + 1]

            def state_at(t, j=j, t0=t0, t1=t1):
                if t <= t0 or t >= t1:
                    return z[j] if t <= t0 else z[j + 1]
                local = _lsoda(system, z[j], np.array([t0, t]))
                if local.status is not SimulationStatus.success:
                    raise _BudgetExceeded(local.status)
                if time.perf_counter() > system.deadline:
                    raise _BudgetExceeded(SimulationStatus.time_limit)
                return local.z[-1]

            def g_at(t, wheel=wheel, state_at=state_at):
                return switching_function(state_at(t)[:N_STATE], p)[wheel]

            try:
                ts = brentq(g_at, t0, t1, xtol=1e-12 * max(1.0, t1), rtol=1e-12)
                found.append((ts, wheel + 1, MODES[int(drive[j + 1, wheel])], state_at(ts)))
            except _BudgetExceeded as stop:
                return _Attempt(t_grid, z, [], stop.status, f"switch location: {stop.status.value}")
    if not found:
        return attempt
    t_all = np.concatenate([t_grid, [f[0] for f in found]])
    z_all = np.concatenate([z, np.array([f[3] for f in found])])
    order = np.argsort(t_all, kind="stable")
    switches = sorted((Switch(float(f[0]), f[1], f[2]) for f in found), key=lambda s: s.time)
    return _Attempt(t_all[order], z_all[order], switches, attempt.status, attempt.message, attempt.stats)


def _merge_events(sol):
    """Grid samples and switch samples in time order, with the list of switches."""
    times, states, switches = [sol.t], [sol.y.T], []
    for k, (te, ye) in enumerate(zip(sol.t_events, sol.y_events, strict=True)):
        wheel, mode = k // 2 + 1, MODES[1] if k % 2 == 0 else MODES[0]
        switches += [Switch(float(t), wheel, mode) for t in te]
        if len(te):
            times.append(te)
            states.append(ye)
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], np.concatenate(states)[order], sorted(switches, key=lambda s: s.time)


def _result(basis, lam, system, attempt, n_sens, method, fallback_from, wall) -> SimulationResult:
    ok = attempt.status is SimulationStatus.success
    t, z = attempt.t, attempt.z
    xs = z[:, :N_STATE]
    n = t.size
    s_long = np.full((n, 2), np.nan)
    s_lat = np.full((n, 2), np.nan)
    driving = np.zeros((n, 2), dtype=bool)
    if ok:
        for j in range(n):
            s_long[j], s_lat[j], _, driving[j] = wheel_slips(xs[j], system.p)
    q = N_STATE + N_STATE * n_sens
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
        switches=attempt.switches,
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
    )
