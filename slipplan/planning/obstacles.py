"""The obstacle task 1S_obs: keep the axle midpoint a margin away from discs (Sect. 3, "obstacle avoidance").

A disc k is (c_k, r_k) in the plane of the axle midpoint (x, y); r_k already includes the
robot's footprint (its half-width and any safety distance the user wants beyond the margin).
The clearance is d_k(t) = |(x, y)(t) - c_k| - r_k, and the task map (a C^1 penalty of the
clearance deficit, the form of Eq. 36's integral) is

    1K = int_0^T sum_k 1/2 (m' - d_k(t))_+^2 dt,    m' = margin + AIM_OFFSET,

with its exact row 1J = -int sum_k (m' - d_k)_+ n_k^T J_xy(t) dt, n_k the unit vector from c_k to
(x, y) and J_xy the position rows of J(t) from the variational equation (Eq. 45).  Both are
trapezoid sums on the uniform grid of :data:`SAMPLES` points that the simulation interpolates
(``simulate(..., samples=SAMPLES)``): 1J is the exact derivative of that sum.  The task aims at
m' rather than m so that the constraint it serves, d_k >= m at every integrator step of the
re-simulated plan (:meth:`ObstacleTask.check`), is met with room between the grid's samples.
"""

from __future__ import annotations

import numpy as np

from slipplan.planning.constraint import Check, path_points
from slipplan.validation import LIMITS, check, require

SAMPLES = 801  # trapezoid nodes on [0, T]: 5 ms apart at T = 4 s
AIM_OFFSET = 0.01  # m: the penalty starts this far outside the margin


def clearances(xy: np.ndarray, obstacles: np.ndarray) -> np.ndarray:
    """d_k at each point, shape (n, n_discs); xy (n, 2), obstacles (n_discs, 3) rows (x, y, r)."""
    offset = xy[:, None, :] - obstacles[None, :, :2]
    return np.linalg.norm(offset, axis=2) - obstacles[None, :, 2]


def checked_obstacles(obstacles) -> np.ndarray:
    """``scenario.obstacles`` as an (n, 3) array of finite (x, y, r > 0), or an error naming the key."""
    rows = [] if obstacles is None else list(obstacles)
    for k, disc in enumerate(rows):
        ok = isinstance(disc, list | tuple | np.ndarray) and len(disc) == 3
        require(ok, f"scenario.obstacles[{k}]", f"needs [x, y, r], got {disc!r}")
        for name, value in zip(("x", "y", "r"), disc, strict=True):
            check(f"scenario.obstacles[{k}] {name}", value, LIMITS[f"scenario.obstacles.{name}"])
    return np.asarray(rows, dtype=float).reshape(-1, 3)


def penalty(xy, j_xy, obstacles: np.ndarray, margin: float, weights: np.ndarray) -> tuple[float, np.ndarray]:
    """(1K, 1J): sum_n w_n sum_k 1/2 (m' - d_k)_+^2 over the points ``xy`` (n, 2) with their
    sensitivities ``j_xy`` = d(x, y)/dlambda (n, 2, s), and its exact row; ``weights`` w (n,) are a
    quadrature's (the task's trapezoid, or nmpc's samples)."""
    offset = xy[:, None, :] - obstacles[None, :, :2]
    dist = np.maximum(np.linalg.norm(offset, axis=2), 1e-12)
    deficit = np.maximum(margin + AIM_OFFSET - (dist - obstacles[None, :, 2]), 0.0)
    value = float(weights @ (0.5 * deficit**2).sum(axis=1))
    grad_xy = -(deficit[:, :, None] * offset / dist[:, :, None]).sum(axis=1)  # d integrand / d(x, y)
    return value, np.einsum("n,ni,nis->s", weights, grad_xy, j_xy)


class ObstacleTask:
    """1S_obs over the discs ``obstacles`` ((n, 3) rows x, y, r) with clearance ``margin`` [m]."""

    name = "obstacles"
    decay = 1.0  # gamma1: 1K shrinks by about half per step (the penalty is quadratic)
    samples = SAMPLES  # the simulation's uniform grid the task integrates on

    def __init__(self, obstacles=(), margin: float = 0.05) -> None:
        self.obstacles = checked_obstacles(obstacles)
        self.margin = check("objective.margin", margin)

    def value_and_jacobian(self, sim, basis, lam):
        if sim.sensitivities is None or sim.t.size != self.samples:
            raise ValueError(f"the obstacle task needs a simulation with samples={self.samples}")
        weights = _trapezoid_weights(sim.t)
        return penalty(sim.x[:, :2], sim.sensitivities[:, :2, :], self.obstacles, self.margin, weights)

    def check(self, sim, basis, lam) -> Check:
        """The smallest clearance over the integrator's steps and the samples against the margin."""
        t, x = path_points(sim)
        if not len(self.obstacles):
            return Check(self.name, np.inf, self.margin, 0.0, "no disc", lower=True)
        d = clearances(x[:, :2], self.obstacles)
        j, k = np.unravel_index(int(np.argmin(d)), d.shape)
        cx, cy, r = self.obstacles[k]
        where = f"disc {k + 1} ({cx:g}, {cy:g}, r = {r:g})"
        return Check(self.name, float(d[j, k]), self.margin, float(t[j]), where, lower=True)


def obstacle_task(task) -> ObstacleTask | None:
    """The obstacle task of ``task`` (a task, a stack or None), if it has one with at least one disc."""
    members = getattr(task, "tasks", [task])  # a stack's tasks, or the task itself
    found = next((t for t in members if isinstance(t, ObstacleTask)), None)
    return found if found is not None and len(found.obstacles) else None


def inside_a_margin(task: ObstacleTask, point, name: str, key: str) -> str:
    """'' if the position ``point`` (the plan's ``name``: start or target, config key ``key``) keeps
    ``task``'s margin from every disc, else a sentence saying which disc's margin it lies within: no
    motion from or to there keeps it."""
    d = clearances(np.asarray(point, dtype=float)[None, :2], task.obstacles)[0]
    for k in np.flatnonzero(d < task.margin):
        cx, cy, r = task.obstacles[k]
        return (
            f"The {name} ({point[0]:g}, {point[1]:g}) lies within the margin of disc {k + 1} "
            f"({cx:g}, {cy:g}, r = {r:g}): d - margin = {d[k] - task.margin:.3g} m. Move the disc, "
            f"or change {key} or objective.margin."
        )
    return ""


def _trapezoid_weights(t: np.ndarray) -> np.ndarray:
    """w with w @ f = the trapezoid rule of f sampled at t."""
    dt = np.diff(t)
    w = np.zeros_like(t)
    w[:-1] += 0.5 * dt
    w[1:] += 0.5 * dt
    return w
