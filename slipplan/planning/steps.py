"""The task-priority step of Eq. 47, shared by the ECSA and the damped (robust) method.

    dlambda = gamma0 0J^T 0G_mu^-1 0e + gamma1 (I - 0J^T 0G_mu^-1 0J) 1J# 1K,   0G_mu = 0J 0J^T + mu I

with 1J# = 1J^T / (1J 1J^T).  At mu = 0 it is Eq. 47 (Eq. 46 without a task); mu > 0 is the
Levenberg-Marquardt damping of the robust method, whose null-space projector is damped alike.
"""

from __future__ import annotations

import numpy as np

SINGULAR_COND = 1e12  # condition number of the mobility matrix 0G treated as singular


def task_priority_step(j0, e0, j1, value, gamma0: float, gamma1: float, mu: float = 0.0) -> np.ndarray:
    """The step of Eq. 47 with the damping ``mu`` (the secondary part only where j1 is given and nonzero).

    Parameters
    ----------
    j0 : ndarray, shape (3, s)
        0J = C J(T) (Eqs. 43, 45).
    e0 : ndarray, shape (3,)
        0e = y(T) - y_d.
    j1 : ndarray, shape (s,), or None
        1J, the secondary task's gradient; ``value`` is its 1K.
    """
    g_mu = j0 @ j0.T + mu * np.eye(j0.shape[0])
    step = gamma0 * (j0.T @ np.linalg.solve(g_mu, e0))
    if j1 is not None and gamma1 > 0:
        norm2 = float(j1 @ j1)
        if norm2 > 0:
            j1_pinv = j1 / norm2
            step = step + gamma1 * value * (j1_pinv - j0.T @ np.linalg.solve(g_mu, j0 @ j1_pinv))
    return step


def mobility_condition(j0, j1=None) -> float:
    """cond(0G), 0G = 0J 0J^T; inf if 0J or 1J is not finite.  Above SINGULAR_COND no step is taken."""
    if not (np.all(np.isfinite(j0)) and (j1 is None or np.all(np.isfinite(j1)))):
        return np.inf
    return float(np.linalg.cond(j0 @ j0.T))
