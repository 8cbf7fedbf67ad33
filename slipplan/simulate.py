"""Simulation of the switched system with its variational equation (Eqs. 9, 11, 45).

The integrator is LSODA (ODEPACK, through :func:`scipy.integrate.odeint`) with a
compiled right-hand side and a banded, compiled Jacobian.  Where LSODA fails (a
step-size collapse along a switching surface, too much work), the run is
repeated with Radau and the result says so.  Nothing here raises on an
integration failure: the result carries ``status`` and ``message``.
"""

from __future__ import annotations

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

MODES = ("braking", "driving")


@dataclass(frozen=True)
class IntegratorOptions:
    """Tolerances and limits of the integrator.

    ``rtol``/``atol`` apply to every component of the augmented state, the
    variational equation included, so J(T) is as accurate as x(T).
    """

    rtol: float = 1e-8
    atol: float = 1e-10
    max_steps: int = 200_000
    fallback: str | None = "Radau"
    #: LSODA's highest Adams (non-stiff) order (ODEPACK's default 12).  Lowering it
    #: to 1 cuts one case (concrete, Fig. 3's lambda_0: 8,383 -> 559 steps) but
    #: makes the planning runs 10-20x slower, so it stays at 12.
    max_order_nonstiff: int = 12

    def __post_init__(self) -> None:
        if not (0 < self.rtol < 1 and self.atol > 0):
            raise ValueError("need 0 < rtol < 1 and atol > 0")
        if self.max_steps < 1:
            raise ValueError("max_steps must be >= 1")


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
    integrals: dict[str, float]
    status: str  # "success" or "failure"
    message: str
    method: str
    n_steps: int
    n_rhs: int
    n_jac: int
    wall_s: float

    @property
    def success(self) -> bool:
        return self.status == "success"

    @property
    def x_final(self) -> np.ndarray:
        return self.x[-1]


def _lsoda(z0, t_out, args, opts):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the outcome is read from infodict below
        z, info = odeint(
            augmented_rhs,
            z0,
            t_out,
            args=args,
            Dfun=augmented_jacobian_banded,
            ml=BAND,
            mu=BAND,
            rtol=opts.rtol,
            atol=opts.atol,
            mxstep=opts.max_steps,
            mxordn=opts.max_order_nonstiff,
            full_output=True,
            tfirst=True,
        )
    ok = info["message"] == "Integration successful." and np.all(np.isfinite(z))
    stats = (int(info["nst"][-1]), int(info["nfe"][-1]), int(info["nje"][-1]))
    return z, ok, info["message"], stats


def _solve_ivp(method, z0, t_out, args, opts, events=None):
    """scipy's solve_ivp, with switch events when ``events`` is given."""
    kw = (
        dict(jac=augmented_jacobian_dense)
        if method == "Radau"
        else dict(jac=augmented_jacobian_banded, lband=BAND, uband=BAND)
    )
    sol = solve_ivp(
        augmented_rhs,
        (t_out[0], t_out[-1]),
        z0,
        method=method,
        t_eval=t_out,
        args=args,
        rtol=opts.rtol,
        atol=opts.atol,
        events=events,
        **kw,
    )
    ok = sol.status == 0 and np.all(np.isfinite(sol.y))
    stats = (0, int(sol.nfev), int(sol.njev))  # solve_ivp does not report its step count
    return sol, ok, sol.message, stats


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
) -> SimulationResult:
    """Simulate x from x0 over [0, T] under u = Ps lambda, with J(t) if ``sensitivity``.

    Parameters
    ----------
    n_output : int
        0 returns only t = 0 and T (what the planner needs; ODEPACK's LSODA
        through odeint, the fastest path).  Otherwise a uniform grid of
        ``n_output`` points (plus a geometric grid over the start-up transient)
        and every braking/driving switch time.
    switch_location : {"refine", "events"}
        "refine": LSODA samples the grid, and each change of mode between two
        samples is located by root-finding the switching function on a local
        re-integration (fast; a switch and its reversal inside one sample
        interval are not seen).  "events": solve_ivp's event location at every
        step (sees every switch, about 5x slower).
    method : {"LSODA", "Radau"}
        The primary method; on failure ``options.fallback`` is tried.
    """
    lam = basis.check(lam)
    x0 = np.asarray(x0, dtype=float)
    if x0.shape != (N_STATE,):
        raise ValueError(f"x0 must have shape (10,), got {x0.shape}")
    p = model.pack()
    n_sens = basis.n_params if sensitivity else 0
    z0 = np.zeros(augmented_size(n_sens))
    z0[:N_STATE] = x0
    args = (p, lam, basis.order, basis.omega, n_sens)
    start = time.perf_counter()
    dense = n_output > 0
    t_grid = _output_grid(basis.horizon, n_output) if dense else np.array([0.0, basis.horizon])
    attempts = [method] + ([options.fallback] if options.fallback and options.fallback != method else [])
    for used in attempts:
        t_out, z, switches, ok, msg, stats = _integrate(
            used, z0, t_grid, args, options, p, dense, switch_location
        )
        if ok:
            break
    msg = msg if used == method else f"{method} failed; {used}: {msg}"
    wall = time.perf_counter() - start
    return _result(basis, lam, p, t_out, z, n_sens, switches, ok, msg, used, stats, wall)


def _integrate(method, z0, t_grid, args, opts, p, dense, switch_location):
    """One attempt: (t, z, switches, ok, message, stats)."""
    if method == "LSODA" and (not dense or switch_location == "refine"):
        z, ok, msg, stats = _lsoda(z0, t_grid, args, opts)
        if ok and dense:
            return (*_refine_switches(t_grid, z, args, opts, p), ok, msg, stats)
        return t_grid, z, [], ok, msg, stats
    sol, ok, msg, stats = _solve_ivp(method, z0, t_grid, args, opts, _switch_events(p) if dense else None)
    if not ok:
        return t_grid[:1], z0[None, :], [], ok, msg, stats
    if dense:
        return (*_merge_events(sol), ok, msg, stats)
    return sol.t, sol.y.T, [], ok, msg, stats


START_UP_SAMPLES = 40  # geometric samples on [1e-9 s, 1e-2 T]: the start-up transient is microseconds long


def _output_grid(horizon: float, n_output: int) -> np.ndarray:
    start_up = np.geomspace(1e-9, 1e-2 * horizon, START_UP_SAMPLES)
    return np.union1d(np.linspace(0.0, horizon, n_output), start_up)


def _refine_switches(t_grid, z, args, opts, p):
    """Locate each mode change between samples by Brent's method on x(t) from the earlier sample."""
    n = z.shape[0]
    g = np.array([switching_function(z[j, :N_STATE], p) for j in range(n)])
    drive = g > 0
    found = []
    for wheel in (0, 1):
        for j in np.flatnonzero(drive[1:, wheel] != drive[:-1, wheel]):
            t0, t1, z_start = t_grid[j], t_grid[j + 1], z[j]

            def state_at(t, t0=t0, z_start=z_start):
                if t <= t0:
                    return z_start
                zz, _, _, _ = _lsoda(z_start, np.array([t0, t]), args, opts)
                return zz[-1]

            def g_at(t, wheel=wheel, state_at=state_at):
                return switching_function(state_at(t)[:N_STATE], p)[wheel]

            ts = brentq(g_at, t0, t1, xtol=1e-12 * max(1.0, t1), rtol=1e-12)
            found.append((ts, wheel + 1, MODES[int(drive[j + 1, wheel])], state_at(ts)))
    if not found:
        return t_grid, z, []
    t_all = np.concatenate([t_grid, [f[0] for f in found]])
    z_all = np.concatenate([z, np.array([f[3] for f in found])])
    order = np.argsort(t_all, kind="stable")
    switches = sorted((Switch(float(f[0]), f[1], f[2]) for f in found), key=lambda s: s.time)
    return t_all[order], z_all[order], switches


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


def _result(basis, lam, p, t, z, n_sens, switches, ok, msg, method, stats, wall):
    xs = z[:, :N_STATE]
    u = basis.controls(t, lam)
    n = t.size
    s_long = np.full((n, 2), np.nan)
    s_lat = np.full((n, 2), np.nan)
    driving = np.zeros((n, 2), dtype=bool)
    if ok:
        for j in range(n):
            s_long[j], s_lat[j], _, driving[j] = wheel_slips(xs[j], p)
    q = N_STATE + N_STATE * n_sens
    integrals = dict(zip(INTEGRAL_NAMES, map(float, z[-1, q : q + N_INTEGRALS]), strict=True))
    jac = z[-1, N_STATE:q].reshape(n_sens, N_STATE).T.copy() if n_sens else None
    slip_jac = z[-1, q + N_INTEGRALS :].copy() if n_sens else None
    return SimulationResult(
        t=t,
        x=xs,
        u=u,
        s_long=s_long,
        s_lat=s_lat,
        driving=driving,
        switches=switches,
        jacobian=jac,
        slip_jacobian=slip_jac,
        integrals=integrals,
        status="success" if ok else "failure",
        message=msg.strip(),
        method=method,
        n_steps=stats[0],
        n_rhs=stats[1],
        n_jac=stats[2],
        wall_s=wall,
    )
