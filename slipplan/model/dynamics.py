"""Switched dynamics of the slipping Pioneer 2DX (Sect. 4, Eqs. 8-11, 48), with the exact Jacobian.

State x = (w, w_dot) in R^10, w = (x, y, l theta, r phi1, r phi2), theta = w3 / l.

    P w_ddot = Fs(w, w_dot) + B u,   P = diag(m, m, I/l^2, I_w/r^2, I_w/r^2),
    B = (1/r) [0_{3x2}; I_2],        Fs = sum_i A_iL^T F_f,i + A_S^T F_r,i  (Eqs. 8, 10)

with A_S = (sin th, -cos th, 0, 0, 0) the lateral row and A_iL =
(cos th, sin th, +-1, -delta_i1, -delta_i2) the longitudinal rows of Eq. 48.
The four modes of Table 1 are selected inside :func:`slipplan.model.slip.wheel_force`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipplan.model.params import (
    P_EPS,
    P_HALF_AXLE,
    P_INERTIA,
    P_MASS,
    P_RADIUS,
    P_WHEEL_INERTIA,
)
from slipplan.model.slip import wheel_force, wheel_slip

N_STATE = 10
N_OUTPUT = 3
#: The wheel modes of Table 1, in the order of the switching function's sign (<= 0, > 0).
MODES = ("braking", "driving")


@njit(cache=True)
def constraint_velocities(x, p):
    """A(w) w_dot (Eq. 48): (lateral slip, longitudinal slip of wheel 1, of wheel 2)."""
    th = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(th), math.sin(th)
    forward = c * x[5] + s * x[6]
    lateral = s * x[5] - c * x[6]
    return lateral, forward + x[7] - x[8], forward - x[7] - x[9]


@njit(cache=True)
def mass_diagonal(p):
    """Diagonal of P(w) (Sect. 4), as a tuple (no allocation: it is read at every right-hand side)."""
    l, r = p[P_HALF_AXLE], p[P_RADIUS]
    iw = p[P_WHEEL_INERTIA] / (r * r)
    return (p[P_MASS], p[P_MASS], p[P_INERTIA] / (l * l), iw, iw)


@njit(cache=True)
def slip_forces_and_jacobian(x, p):
    """Generalized slip reaction forces Fs (Eqs. 8, 10) and their partials.

    Returns (fs, dfs_dtheta, dfs_dwdot): shapes (5,), (5,), (5, 5).
    """
    th = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(th), math.sin(th)
    xd, yd = x[5], x[6]
    forward = c * xd + s * yd
    lateral = s * xd - c * yd
    v_cog = math.sqrt(xd * xd + yd * yd)
    # partials of v_CoG with respect to (x_dot, y_dot); zero at rest (Eq. 5 only)
    vx = xd / v_cog if v_cog > 0.0 else 0.0
    vy = yd / v_cog if v_cog > 0.0 else 0.0
    rows = np.zeros((7, 5))  # one allocation for the three results (this runs at every right-hand side)
    fs, dth, dwd = rows[0], rows[1], rows[2:]
    # partials of the local variables over (theta, xd, yd, w3d, w4d, w5d)
    g_lat = (forward, s, -c, 0.0, 0.0, 0.0)
    for i in range(2):
        sign = 1.0 if i == 0 else -1.0
        v_roll = x[8 + i]
        a_long = forward + sign * x[7] - v_roll
        ff, fr, dff, dfr = wheel_force(a_long, lateral, v_roll, v_cog, p, i)
        g_long = (-lateral, c, s, sign, -1.0 if i == 0 else 0.0, -1.0 if i == 1 else 0.0)
        g_roll = (0.0, 0.0, 0.0, 0.0, 1.0 if i == 0 else 0.0, 1.0 if i == 1 else 0.0)
        g_cog = (0.0, vx, vy, 0.0, 0.0, 0.0)
        # Fs += A_iL^T F_f + A_S^T F_r
        fs[0] += c * ff + s * fr
        fs[1] += s * ff - c * fr
        fs[2] += sign * ff
        fs[3 + i] -= ff
        df_th = _chain_rule(dff, g_long, g_lat, g_roll, g_cog, 0)
        dr_th = _chain_rule(dfr, g_long, g_lat, g_roll, g_cog, 0)
        dth[0] += -s * ff + c * fr + c * df_th + s * dr_th
        dth[1] += c * ff + s * fr + s * df_th - c * dr_th
        dth[2] += sign * df_th
        dth[3 + i] -= df_th
        for k in range(5):
            df_k = _chain_rule(dff, g_long, g_lat, g_roll, g_cog, k + 1)
            dr_k = _chain_rule(dfr, g_long, g_lat, g_roll, g_cog, k + 1)
            dwd[0, k] += c * df_k + s * dr_k
            dwd[1, k] += s * df_k - c * dr_k
            dwd[2, k] += sign * df_k
            dwd[3 + i, k] -= df_k
    return fs, dth, dwd


@njit(cache=True)
def _chain_rule(d_local, g_long, g_lat, g_roll, g_cog, k):
    """dF/dv_k, v = (theta, x_dot, y_dot, w3_dot, w4_dot, w5_dot), from dF/d(a_long, a_lat, v_roll, v_CoG).

    A scalar per call, not an array: this runs at every right-hand side.
    """
    return d_local[0] * g_long[k] + d_local[1] * g_lat[k] + d_local[2] * g_roll[k] + d_local[3] * g_cog[k]


@njit(cache=True)
def acceleration_and_jacobian(x, u, p):
    """w_ddot = P^-1 (Fs + B u) and its partials (d/dtheta, d/dw_dot)."""
    fs, dth, dwd = slip_forces_and_jacobian(x, p)
    mdiag = mass_diagonal(p)
    r = p[P_RADIUS]
    fs[3] += u[0] / r
    fs[4] += u[1] / r
    for k in range(5):
        inv_m = 1.0 / mdiag[k]
        fs[k] *= inv_m
        dth[k] *= inv_m
        for j in range(5):
            dwd[k, j] *= inv_m
    return fs, dth, dwd


@njit(cache=True)
def state_jacobian(x, u, p):
    """The exact 10x10 Jacobian d(f + g u)/dx (Eq. 17, A(t)); g is constant."""
    _, dth, dwd = acceleration_and_jacobian(x, u, p)
    a = np.zeros((N_STATE, N_STATE))
    for k in range(5):
        a[k, 5 + k] = 1.0
        a[5 + k, 2] = dth[k] / p[P_HALF_AXLE]
        for j in range(5):
            a[5 + k, 5 + j] = dwd[k, j]
    return a


@njit(cache=True)
def wheel_slips(x, p):
    """Per-wheel (s_L, s_S, s_Res, driving) arrays, shape (2,) each (Table 1, Eq. 2)."""
    lateral, long1, long2 = constraint_velocities(x, p)
    s_long = np.empty(2)
    s_lat = np.empty(2)
    s_res = np.empty(2)
    driving = np.empty(2, dtype=np.bool_)
    for i in range(2):
        a_long = long1 if i == 0 else long2
        s_long[i], s_lat[i], s_res[i], driving[i] = wheel_slip(a_long, lateral, x[8 + i], p)
    return s_long, s_lat, s_res, driving


def output(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """y = k(w) = (w1, w2, w3 / l) = (x, y, theta) (Sect. 4)."""
    return np.array([x[0], x[1], x[2] / p[P_HALF_AXLE]])


def output_matrix(p: np.ndarray) -> np.ndarray:
    """C = dk/dx, 3x10 (Eq. 17)."""
    c = np.zeros((N_OUTPUT, N_STATE))
    c[0, 0] = c[1, 1] = 1.0
    c[2, 2] = 1.0 / p[P_HALF_AXLE]
    return c


@njit(cache=True)
def switching_function(x, p):
    """Per wheel v_R u_f - v_We^2: positive while driving, else braking (Table 1).

    v_R cos(alpha) > v_W  <=>  v_R u_f > v_W^2 with u_f the contact point's forward speed.
    """
    lateral, long1, long2 = constraint_velocities(x, p)
    eps2 = p[P_EPS] * p[P_EPS]
    out = np.empty(2)
    for i in range(2):
        a_long = long1 if i == 0 else long2
        v_roll = x[8 + i]
        u_f = a_long + v_roll
        out[i] = v_roll * u_f - (u_f * u_f + lateral * lateral + eps2)
    return out
