"""The linear algebra of the compiled BDF's Newton iteration, and its error norm.

The Newton matrix of the whole augmented system is diag(I - cA, ..., I - cA, I): one 10 x 10
matrix shared by the state and every column of J, solved through its 5 x 5 Schur complement
(A = [[0, I], [A21, A22]] for x = (w, w_dot)).  The error norm is the largest RMS of four groups
of z (x, J, the integrals, the slip gradient), as CVODES combines the state's and the
sensitivities' norms.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipplan.model.dynamics import N_STATE
from slipplan.simulation.augmented import N_INTEGRALS


@njit(cache=True, error_model="numpy", fastmath=True)
def group_mean_square(v, weight, lo, hi):
    total = 0.0
    for i in range(lo, hi):
        r = v[i] * weight[i]
        total += r * r
    return total / (hi - lo) if hi > lo else 0.0


@njit(cache=True, error_model="numpy")
def norm(v, weight, n_sens):
    """The largest RMS of v * weight over the groups of z: x, J, the integrals, the slip gradient.

    As CVODES combines the state's and the sensitivities' norms; one RMS over all of z
    would let the 4 integrals' errors hide among the 10 s + 14 other components.
    (One square root, of the largest mean square: the same number, as sqrt is monotone.)
    """
    q = N_STATE + N_STATE * n_sens
    m = group_mean_square(v, weight, 0, N_STATE)
    m = max(m, group_mean_square(v, weight, N_STATE, q))
    m = max(m, group_mean_square(v, weight, q, q + N_INTEGRALS))
    return math.sqrt(max(m, group_mean_square(v, weight, q + N_INTEGRALS, v.shape[0])))


@njit(cache=True, error_model="numpy")
def weights(atol, rtol, z, weight):
    for i in range(z.shape[0]):
        weight[i] = 1.0 / (atol[i] + rtol * abs(z[i]))


@njit(cache=True, error_model="numpy")
def newton_matrix(a, c, newton):
    """The factors of I - c A that :func:`_newton_update` solves with, for A = [[0, I], [A21, A22]].

    x = (w, w_dot), so the top half of every row block of A is (0, I) and I - c A has the 5 x 5
    Schur complement S = I - c A22 - c^2 A21.  newton[0] = S^-1 (Gauss-Jordan elimination with
    partial pivoting), newton[1] = c A21.
    """
    n = N_STATE // 2
    w = np.empty((n, 2 * n))
    for i in range(n):
        for j in range(n):
            w[i, j] = -c * a[n + i, n + j] - c * c * a[n + i, j]
            w[i, n + j] = 0.0
            newton[1, i, j] = c * a[n + i, j]
        w[i, i] += 1.0
        w[i, n + i] = 1.0
    for k in range(n):
        pk = k
        for i in range(k + 1, n):
            if abs(w[i, k]) > abs(w[pk, k]):
                pk = i
        if pk != k:
            for j in range(2 * n):
                w[k, j], w[pk, j] = w[pk, j], w[k, j]
        inv = 1.0 / w[k, k]
        for j in range(2 * n):
            w[k, j] *= inv
        for i in range(n):
            if i != k:
                f = w[i, k]
                if f != 0.0:
                    for j in range(k, 2 * n):
                        w[i, j] -= f * w[k, j]
    for i in range(n):
        for j in range(n):
            newton[0, i, j] = w[i, n + j]


@njit(cache=True, error_model="numpy", fastmath=True)
def newton_update(f, z, d, dz, psi, c, newton, weight, n_sens):
    """One Newton update dz = diag(M, ..., M, I)^-1 (c f - psi - d), added to z and d; returns |dz|.

    M = I - c A acts on the state and on every column of J: with a block's residual (r1, r2)
    split into its w and w_dot halves, M (a, b) = (r1, r2) is b = S^-1 (r2 + c A21 r1),
    a = r1 + c b (:func:`newton_matrix`).  The integrals' rows are the identity.  The norm is
    :func:`norm`'s (the largest RMS of the four groups).
    """
    n = N_STATE // 2
    nz = z.shape[0]
    for i in range(nz):
        dz[i] = c * f[i] - psi[i] - d[i]
    s_inv, c_a21 = newton[0], newton[1]
    for blk in range(n_sens + 1):
        o = N_STATE * blk
        for i in range(n):  # r2 + c A21 r1, in place of r2
            acc = dz[o + n + i]
            for j in range(n):
                acc += c_a21[i, j] * dz[o + j]
            dz[o + n + i] = acc
        t0, t1, t2, t3, t4 = dz[o + 5], dz[o + 6], dz[o + 7], dz[o + 8], dz[o + 9]  # in registers
        for i in range(n):
            b = s_inv[i, 0] * t0 + s_inv[i, 1] * t1 + s_inv[i, 2] * t2 + s_inv[i, 3] * t3 + s_inv[i, 4] * t4
            dz[o + n + i] = b
            dz[o + i] += c * b
    for i in range(nz):
        z[i] += dz[i]
        d[i] += dz[i]
    return norm(dz, weight, n_sens)
