"""The task-priority step of Eq. 47: undamped (ECSA) and damped (the robust method).

    dlambda = gamma0 0J^T 0G^-1 0e + gamma1 (I - 0J^T 0G^-1 0J) 1J# 1K,    1J# = 1J^T / (1J 1J^T)

``ecsa_step`` is this with 0G = 0J 0J^T (Eq. 47; Eq. 46 without a task); ``damped_step`` puts
0G + mu I in both places (Levenberg-Marquardt, its null-space projector damped alike) with
gamma0 = 1.  They are the same formula at mu = 0 but not the same floating-point operations:
ECSA applies 0G^-1 to 0J and then to 1J#, the damped step to 0J 1J#.  Each method's stored
numbers are those of its own order of operations, so both are kept as they are.
"""

from __future__ import annotations

import numpy as np

SINGULAR_COND = 1e12  # condition number of the mobility matrix 0G treated as singular


def mobility_condition(j0, j1=None) -> float:
    """cond(0G), 0G = 0J 0J^T; inf if 0J or 1J is not finite.  Above SINGULAR_COND no step is taken."""
    if not (np.all(np.isfinite(j0)) and (j1 is None or np.all(np.isfinite(j1)))):
        return np.inf
    return float(np.linalg.cond(j0 @ j0.T))


def task_pseudo_inverse(j1) -> np.ndarray | None:
    """1J# = 1J^T (1J 1J^T)^-1 of the secondary task's row 1J, shape (s,); None without one or at 1J = 0."""
    if j1 is None:
        return None
    norm2 = float(j1 @ j1)
    return j1 / norm2 if norm2 > 0 else None


def ecsa_step(j0, e0, j1, value: float, decay: tuple[float, float]) -> np.ndarray:
    """Eq. 47 (Eq. 46 where ``j1`` is None or gamma1 = 0).

    j0 : ndarray, shape (3, s), 0J = C J(T) (Eqs. 43, 45); e0 : shape (3,), 0e = y(T) - y_d;
    j1 : shape (s,) or None, 1J, with ``value`` its 1K; decay : (gamma0, gamma1).
    """
    g = j0 @ j0.T
    step = decay[0] * (j0.T @ np.linalg.solve(g, e0))
    j1_pinv = task_pseudo_inverse(j1) if decay[1] > 0 else None
    if j1_pinv is not None:
        projected = j1_pinv - j0.T @ (np.linalg.solve(g, j0) @ j1_pinv)  # 0P 1J#
        step = step + decay[1] * projected * value
    return step


def damped_step(j0, e0, j1, value: float, gamma1: float, mu: float) -> np.ndarray:
    """0J^T (0G + mu I)^-1 0e, plus gamma1 1K (I - 0J^T (0G + mu I)^-1 0J) 1J# where ``j1`` is given."""
    g_mu = j0 @ j0.T + mu * np.eye(j0.shape[0])
    step = j0.T @ np.linalg.solve(g_mu, e0)
    j1_pinv = task_pseudo_inverse(j1) if gamma1 > 0 else None
    if j1_pinv is not None:
        step = step + gamma1 * value * (j1_pinv - j0.T @ np.linalg.solve(g_mu, j0 @ j1_pinv))
    return step
