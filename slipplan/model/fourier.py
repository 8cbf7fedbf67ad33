"""The Fourier rows P(t) = [1, sin wt, cos wt, ..., sin pwt, cos pwt] of Eq. 12, compiled (numba).

Apart from :mod:`slipplan.model.basis`, so that the basis (a small data class) imports no compiler.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True)
def fourier_row(t, order, omega, out):
    """Fill out[:2*order+1] with P(t) = [1, sin wt, cos wt, ..., sin pwt, cos pwt].

    sin kwt and cos kwt by the angle-addition recurrence from sin wt and cos wt (two
    transcendental calls instead of 2p; the recurrence adds about k ulp).
    """
    out[0] = 1.0
    if order == 0:
        return
    s1, c1 = math.sin(omega * t), math.cos(omega * t)
    sk, ck = s1, c1
    for k in range(1, order + 1):
        out[2 * k - 1] = sk
        out[2 * k] = ck
        sk, ck = sk * c1 + ck * s1, ck * c1 - sk * s1


@njit(cache=True)
def fourier_rows(t, order, omega):
    """P(t_j) for every t_j: shape (len(t), 2*order+1)."""
    out = np.empty((t.shape[0], 2 * order + 1))
    for j in range(t.shape[0]):
        fourier_row(t[j], order, omega, out[j])
    return out
