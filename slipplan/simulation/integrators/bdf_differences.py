"""The difference array of the compiled BDF (scipy's ``BDF``: quasi-constant step, kappas 0).

Row k of the array holds the k-th backward difference of the solution, scaled to the step.
Here are its operations on a step: rescale it to a new step size, predict from it, update it
with the corrector's result, and interpolate the last step.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from slipplan.simulation.integrators.bdf_newton import weights

MAX_ORDER = 5
GAMMA = np.concatenate((np.zeros(1), np.cumsum(1.0 / np.arange(1, MAX_ORDER + 1))))
ALPHA = GAMMA  # kappa = 0: the BDF formulas


@njit(cache=True, error_model="numpy")
def _compute_r(order, factor):
    """The matrix that changes the difference array's step size by ``factor`` (scipy's compute_R)."""
    m = np.zeros((order + 1, order + 1))
    m[0, :] = 1.0
    for i in range(1, order + 1):
        for j in range(1, order + 1):
            m[i, j] = (i - 1 - factor * j) / i
    for i in range(1, order + 1):
        for j in range(order + 1):
            m[i, j] *= m[i - 1, j]
    return m


@njit(cache=True, error_model="numpy")
def change_d(d, order, factor):
    """Rescale the difference array to a step ``factor`` times the current one (scipy's change_D)."""
    r = _compute_r(order, factor)
    u = _compute_r(order, 1.0)
    n = order + 1
    ru = np.zeros((n, n))
    for i in range(n):
        for k in range(n):
            for j in range(n):
                ru[i, j] += r[i, k] * u[k, j]
    old = d[:n].copy()
    d[:n] = 0.0
    for k in range(n):  # D[j] = sum_k RU[k, j] D_old[k], contiguous along the components
        for j in range(n):
            f = ru[k, j]
            for i in range(d.shape[1]):
                d[j, i] += f * old[k, i]


@njit(cache=True, error_model="numpy")
def update_differences(diffs, k_ord, d):
    """D[k+2] = d - D[k+1], D[k+1] = d, D[i] += D[i+1] for i = k..0 (scipy's BDF after a step).

    Row by row, so that every inner loop runs along the components (contiguous).
    """
    nz = d.shape[0]
    for i in range(nz):
        diffs[k_ord + 2, i] = d[i] - diffs[k_ord + 1, i]
        diffs[k_ord + 1, i] = d[i]
    for k in range(k_ord, -1, -1):
        for i in range(nz):
            diffs[k, i] += diffs[k + 1, i]


@njit(cache=True, error_model="numpy")
def predict(diffs, k_ord, z_pred, psi, atol, rtol, weight):
    """The predictor sum(D[0..k]), psi = sum(gamma_j D[j]) / alpha_k (scipy's BDF) and the
    error weights 1 / (atol + rtol |z_pred|) of the step; row by row, as above."""
    nz = z_pred.shape[0]
    for i in range(nz):
        z_pred[i] = diffs[0, i]
        psi[i] = 0.0
    for k in range(1, k_ord + 1):
        gamma = GAMMA[k]
        for i in range(nz):
            z_pred[i] += diffs[k, i]
            psi[i] += gamma * diffs[k, i]
    alpha = ALPHA[k_ord]
    for i in range(nz):
        psi[i] /= alpha
    weights(atol, rtol, z_pred, weight)


@njit(cache=True, error_model="numpy")
def interpolate(d, order, t_new, h, t):
    """The BDF interpolant of the last step at t (scipy's BdfDenseOutput)."""
    z = d[0].copy()
    prod = 1.0
    for k in range(order):
        prod *= (t - (t_new - h * k)) / (h * (1 + k))
        z += d[k + 1] * prod
    return z
