"""nmpc's steps within the actuators: the damped Gauss-Newton step with |u_i| <= the robot's limit.

nmpc's step on its coefficients lambda (:mod:`slipplan.tracking.controllers.nmpc`) is the damped
least-squares step d = argmin |J1 d + e1|^2 + mu |d|^2 (its ``damped_pinv``).
Where the held torques it leads to, u_i,k = H_k (lambda + d)_i + o_i,k over the remaining samples
(H_k the interval means of the basis, o an offset the caller adds), would pass the limit L, the
step is that least-squares problem with the linear inequalities |u_i,k| <= L (1 - AIM_SHARE)
instead (:func:`limited_step`, a convex QP solved by SLSQP).  Over the held tail the decision
variables are the held torques themselves, bounded directly (:func:`limited_tail_step`, bounded
least squares).  Where the discs' clearing step would pass the limit, the QP also keeps the
discs' clearances at the predicted samples near them, linearised (:func:`clearance_rows`).  Either
way the controller asks for torques the motors have, and the loop's clip
(:func:`slipplan.tracking.loop.closed_loop`) is a last resort.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import lsq_linear, minimize

AIM_SHARE = 1e-6  # the bound sits this share inside the limit, so that no rounding reaches the clip
QP_MAX_ITER = 100
CLEARANCE_BAND = 0.1  # m: the predicted samples this close to a disc's aim are kept as constraints


def held_rows(hold: np.ndarray) -> np.ndarray:
    """(2 m, 2 n) rows A with A lambda = the held torques (input 1's m samples, then input 2's) of the
    interval-mean rows ``hold`` (m, n) of one input."""
    zero = np.zeros_like(hold)
    return np.block([[hold, zero], [zero, hold]])


def past_limit(hold: np.ndarray, offset: np.ndarray, lam: np.ndarray, limit: float) -> bool:
    """The held torques hold_k lambda_i + offset_k (``hold`` (m, n), ``offset`` (m, 2)) pass ``limit``."""
    u = hold @ np.asarray(lam).reshape(2, -1).T + offset
    return bool(np.max(np.abs(u)) > limit) if u.size else False


def limited_step(j1, e1, mu: float, lam, rows, offset, limit: float, floor=None) -> np.ndarray:
    """argmin |j1 d + e1|^2 + mu |d|^2 subject to |rows (lam + d) + offset| <= limit (1 - AIM_SHARE)
    and, with ``floor`` = (G, b), G d >= b (the discs' linearised clearances, :func:`clearance_rows`;
    where SLSQP finds no point that keeps both, the step without them).

    ``rows`` as :func:`held_rows`; ``offset`` (2 m,) the torque the caller adds to each.  Where the
    bounds cannot all hold at lam + d for any d (lam already past them and SLSQP finds no feasible
    point), SLSQP's last iterate is returned: the caller's clip then acts."""
    n = j1.shape[1]
    h = j1.T @ j1 + mu * np.eye(n)
    g = j1.T @ e1
    bound = limit * (1.0 - AIM_SHARE)
    base = rows @ lam + offset

    def slack(d):
        u = base + rows @ d
        return np.concatenate([bound - u, bound + u])

    constraints = [{"type": "ineq", "fun": slack, "jac": lambda d: np.vstack([-rows, rows])}]
    if floor is not None and len(floor[1]):
        constraints.append(
            {"type": "ineq", "fun": lambda d: floor[0] @ d - floor[1], "jac": lambda d: floor[0]}
        )
    solved = minimize(
        lambda d: 0.5 * d @ h @ d + g @ d,
        np.zeros(n),
        jac=lambda d: h @ d + g,
        constraints=constraints,
        method="SLSQP",
        options={"maxiter": QP_MAX_ITER, "ftol": 1e-15},
    )
    if floor is not None and not solved.success:  # the clearances and the bounds cannot all hold
        return limited_step(j1, e1, mu, lam, rows, offset, limit)
    return solved.x if np.all(np.isfinite(solved.x)) else np.zeros(n)  # no step rather than a NaN one


def clearance_rows(xy, j_xy, obstacles: np.ndarray, aim: float, band: float = CLEARANCE_BAND):
    """(G, b): the rows G d >= b of d_k(t_i) + n_ik^T J_xy(t_i) d >= ``aim`` (the clearance kept, to first
    order) at every point ``xy`` (n, 2), sensitivity ``j_xy`` (n, 2, s), within ``band`` of it."""
    offset = xy[:, None, :] - obstacles[None, :, :2]
    dist = np.maximum(np.linalg.norm(offset, axis=2), 1e-12)
    clear = dist - obstacles[None, :, 2]
    i, k = np.nonzero(clear < aim + band)
    normals = offset[i, k] / dist[i, k, None]  # (m, 2)
    return np.einsum("mi,mis->ms", normals, j_xy[i]), aim - clear[i, k]


def limited_tail_step(g, e1, mu: float, held: np.ndarray, limit: float) -> np.ndarray:
    """The step s (held := held - s) minimising |g s - e1|^2 + mu |s|^2 with |held - s| <= limit
    (1 - AIM_SHARE) for every held torque (``held`` (m, 2), s in its raveled order)."""
    n = g.shape[1]
    bound = limit * (1.0 - AIM_SHARE)
    flat = held.ravel()
    a = np.vstack([g, np.sqrt(mu) * np.eye(n)])
    b = np.concatenate([e1, np.zeros(n)])
    return lsq_linear(a, b, bounds=(flat - bound, flat + bound), method="bvls").x
