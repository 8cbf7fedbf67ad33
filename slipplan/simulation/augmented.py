"""The augmented system integrated by the simulator: state, variational equation and integrals.

Layout of z (n_sens = s with sensitivities, 0 without):

    z[0:10]                     x, the state
    z[10 + 10 j : 20 + 10 j]    column j of J(t), J_dot = A J + B Ps  (Eq. 45), J(0) = 0;
                                a column j >= s is unforced, J_dot = A J: started at a unit
                                vector it is a column of the state transition matrix
    z[q : q + 4], q = 10 + 10 s the running integrals of Table 3:
                                1/2 u^T Gamma u, |A(w) w_dot|^2, v^T v, v_dot^T v_dot
    z[q + 4 : q + 4 + s]        int dH/dx J dt, H = |A w_dot|^2: the slip task Jacobian (Eq. 44)
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipplan.model.dynamics import N_STATE, acceleration_and_jacobian, state_jacobian
from slipplan.model.fourier import fourier_row
from slipplan.model.params import P_GAMMA1, P_GAMMA2, P_HALF_AXLE, P_RADIUS, P_WHEEL_INERTIA

N_INTEGRALS = 4
INTEGRAL_NAMES = ("energy_int", "slip_int", "motion_int", "smooth_int")
#: What each integral of Table 3 is (Eqs. 36, 37 and the paper's two motion measures), and its unit.
INTEGRAL_LABELS = {
    "energy_int": "1/2 int u^T u",
    "slip_int": "int |A w_dot|^2",
    "motion_int": "int v^T v",
    "smooth_int": "int v_dot^T v_dot",
}
INTEGRAL_UNITS = {
    "energy_int": "N^2 m^2 s",
    "slip_int": "m^2/s",
    "motion_int": "m^2/s",
    "smooth_int": "m^2/s^3",
}
BAND = N_STATE - 1  # half bandwidth of the block-diagonal approximate Jacobian


def augmented_size(n_sens: int) -> int:
    return N_STATE + N_STATE * n_sens + N_INTEGRALS + n_sens


@njit(cache=True)
def _controls(t, lam, order, omega, row):
    fourier_row(t, order, omega, row)
    b = 2 * order + 1
    u0 = u1 = 0.0
    for k in range(b):
        u0 += row[k] * lam[k]
        u1 += row[k] * lam[b + k]
    return u0, u1


@njit(cache=True)
def control_vector(t, lam, order, omega):
    """u(t) = Ps(t) lambda (Eq. 12), as the tuple (u1, u2)."""
    return _controls(t, lam, order, omega, np.empty(2 * order + 1))


@njit(cache=True)
def slip_power_gradient(x, p):
    """H = |A(w) w_dot|^2 and dH/dx, shape (10,) (integrand of Eq. 37)."""
    th = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(th), math.sin(th)
    xd, yd = x[5], x[6]
    fwd = c * xd + s * yd
    lat = s * xd - c * yd
    l1 = fwd + x[7] - x[8]
    l2 = fwd - x[7] - x[9]
    h = lat * lat + l1 * l1 + l2 * l2
    g = np.zeros(N_STATE)
    # d/dtheta: d lat = fwd, d l_i = -lat
    g[2] = 2.0 * (lat * fwd - (l1 + l2) * lat) / p[P_HALF_AXLE]
    g[5] = 2.0 * (lat * s + (l1 + l2) * c)
    g[6] = 2.0 * (-lat * c + (l1 + l2) * s)
    g[7] = 2.0 * (l1 - l2)
    g[8] = -2.0 * l1
    g[9] = -2.0 * l2
    return h, g


@njit(cache=True)
def augmented_rhs(t, z, p, lam, order, omega, n_sens):
    """dz/dt of the augmented system (state, Eq. 45, integrals)."""
    dz = np.empty(z.shape[0])
    augmented_rhs_into(t, z, p, lam, order, omega, n_sens, dz)
    return dz


@njit(cache=True)
def augmented_rhs_into(t, z, p, lam, order, omega, n_sens, dz):
    """:func:`augmented_rhs` written into dz (the compiled integrator's form: no allocation of dz)."""
    row = np.empty(2 * order + 1)
    u = _controls(t, lam, order, omega, row)
    x = z[:N_STATE]
    acc, dth, dwd = acceleration_and_jacobian(x, u, p)
    dz[:5] = x[5:]
    dz[5:10] = acc
    inv_l = 1.0 / p[P_HALF_AXLE]
    gain = p[P_RADIUS] / p[P_WHEEL_INERTIA]
    b = 2 * order + 1
    q = N_STATE + N_STATE * n_sens
    h, gh = slip_power_gradient(x, p)
    for j in range(n_sens):
        o = N_STATE + N_STATE * j
        for k in range(5):
            dz[o + k] = z[o + 5 + k]
        for k in range(5):
            v = dth[k] * inv_l * z[o + 2]
            for m in range(5):
                v += dwd[k, m] * z[o + 5 + m]
            dz[o + 5 + k] = v
        if j < b:
            dz[o + 8] += gain * row[j]
        elif j < 2 * b:
            dz[o + 9] += gain * row[j - b]
        # columns j >= 2b are unforced: d x(t) / d x(t0), when z0 starts them at the identity
        g = 0.0
        for k in range(N_STATE):
            g += gh[k] * z[o + k]
        dz[q + N_INTEGRALS + j] = g
    dz[q] = 0.5 * (p[P_GAMMA1] * u[0] * u[0] + p[P_GAMMA2] * u[1] * u[1])
    dz[q + 1] = h
    dz[q + 2] = x[5] * x[5] + x[6] * x[6]
    dz[q + 3] = acc[0] * acc[0] + acc[1] * acc[1]


@njit(cache=True)
def augmented_jacobian_banded(t, z, p, lam, order, omega, n_sens):
    """Block-diagonal approximation diag(A, A, ..., A, 0) of dz_dot/dz in LSODA's banded layout.

    The omitted blocks (dA/dx J and the integrals' rows) only slow Newton's
    convergence a little; the solution's accuracy is set by the exact right-hand side.
    Entry (i, j) is stored at [i - j + BAND, j].
    """
    row = np.empty(2 * order + 1)
    a = state_jacobian(z[:N_STATE], _controls(t, lam, order, omega, row), p)
    band = np.zeros((2 * BAND + 1, z.shape[0]))
    for blk in range(n_sens + 1):
        o = N_STATE * blk
        for i in range(N_STATE):
            for j in range(N_STATE):
                band[i - j + BAND, o + j] = a[i, j]
    return band


@njit(cache=True)
def augmented_jacobian_dense(t, z, p, lam, order, omega, n_sens):
    """The same approximation as a dense matrix (for the Radau fallback)."""
    band = augmented_jacobian_banded(t, z, p, lam, order, omega, n_sens)
    n = z.shape[0]
    out = np.zeros((n, n))
    for blk in range(n_sens + 1):
        o = N_STATE * blk
        for i in range(N_STATE):
            for j in range(N_STATE):
                out[o + i, o + j] = band[i - j + BAND, o + j]
    return out
