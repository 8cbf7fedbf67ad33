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
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import odeint, solve_ivp

from slipplan.basis import FourierBasis
from slipplan.dynamics import N_STATE, output_matrix, wheel_slips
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
    extra: dict = field(default_factory=dict)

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
            full_output=True,
            tfirst=True,
        )
    ok = info["message"] == "Integration successful." and np.all(np.isfinite(z))
    stats = (int(info["nst"][-1]), int(info["nfe"][-1]), int(info["nje"][-1]))
    return z, ok, info["message"], stats


def _radau(z0, t_out, args, opts):
    sol = solve_ivp(
        augmented_rhs,
        (t_out[0], t_out[-1]),
        z0,
        method="Radau",
        t_eval=t_out,
        args=args,
        jac=augmented_jacobian_dense,
        rtol=opts.rtol,
        atol=opts.atol,
    )
    ok = sol.status == 0 and np.all(np.isfinite(sol.y))
    return sol.y.T, ok, sol.message, (int(sol.t.size), int(sol.nfev), int(sol.njev))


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
) -> SimulationResult:
    """Simulate x from x0 over [0, T] under u = Ps lambda, with J(t) if ``sensitivity``.

    Parameters
    ----------
    n_output : int
        0 samples only t = 0 and T (what the planner needs); otherwise a uniform
        grid of ``n_output`` points plus every braking/driving switch time.
    method : {"LSODA", "Radau"}
        The primary method; on failure the other one (``options.fallback``) is tried.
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
    t_out = np.linspace(0.0, basis.horizon, max(n_output, 2))
    start = time.perf_counter()
    runners = {"LSODA": _lsoda, "Radau": _radau}
    z, ok, msg, stats = runners[method](z0, t_out, args, options)
    used = method
    if not ok and options.fallback and options.fallback != method:
        first_msg = msg
        z, ok, msg, stats = runners[options.fallback](z0, t_out, args, options)
        used = options.fallback
        msg = f"{method} failed ({first_msg.strip()}); {used}: {msg}"
    switches: list[Switch] = []
    if ok and n_output > 0:
        switches = _locate_switches(t_out, z[:, :N_STATE], p)
        if switches:
            t_all = np.union1d(t_out, [s.time for s in switches])
            z2, ok2, _, _ = runners[used](z0, t_all, args, options)
            if ok2:
                t_out, z = t_all, z2
    wall = time.perf_counter() - start
    return _result(basis, lam, p, t_out, z, n_sens, switches, ok, msg, used, stats, wall)


def _switching_function(xs: np.ndarray, p: np.ndarray) -> np.ndarray:
    """v_R u_f - v_We^2 per wheel: > 0 driving, <= 0 braking (Table 1)."""
    from slipplan.dynamics import constraint_velocities

    eps2 = p[12] ** 2  # model.P_EPS
    out = np.empty((xs.shape[0], 2))
    for j, x in enumerate(xs):
        lat, l1, l2 = constraint_velocities(x, p)
        for i, a_long in enumerate((l1, l2)):
            v_roll = x[8 + i]
            u_f = a_long + v_roll
            out[j, i] = v_roll * u_f - (u_f * u_f + lat * lat + eps2)
    return out


def _locate_switches(t: np.ndarray, xs: np.ndarray, p: np.ndarray) -> list[Switch]:
    """Switch times by linear interpolation of the switching function between samples."""
    g = _switching_function(xs, p)
    drive = g > 0
    found = []
    for i in range(2):
        for j in np.flatnonzero(drive[1:, i] != drive[:-1, i]):
            g0, g1 = g[j, i], g[j + 1, i]
            frac = g0 / (g0 - g1) if g0 != g1 else 0.5
            ts = float(t[j] + frac * (t[j + 1] - t[j]))
            found.append(Switch(ts, i + 1, MODES[int(drive[j + 1, i])]))
    return sorted(found, key=lambda s: s.time)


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
    integrals = dict(zip(INTEGRAL_NAMES, map(float, z[-1, q : q + N_INTEGRALS])))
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
        extra={"output_matrix": output_matrix(p)},
    )
