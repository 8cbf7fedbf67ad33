"""The regularised, bounded least squares of the identification (:mod:`slipplan.tracking.identification`)."""

from __future__ import annotations

from collections import deque

import numpy as np

REGULARISATION = 1e-7  # (m/s)^2 per unit log-factor^2 (mass: per unit factor^2)


def bounded_solve(a: np.ndarray, b: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """argmin 1/2 t^T a t - b^T t within [lo, hi] (``a`` symmetric positive definite), by a primal
    active set that stays within the bounds: from the clipped unconstrained minimum, the free
    components are solved with the fixed ones at their bounds and moved toward that solution as far
    as the bounds let them (a component that meets its bound is fixed there); once the step is a
    full one, a fixed component whose gradient points inside is freed, until none does."""
    theta = np.clip(np.linalg.solve(a, b), lo, hi)
    fixed = (theta <= lo) | (theta >= hi)
    for _ in range(10 * b.size + 10):
        target = theta.copy()
        free = ~fixed
        if free.any():
            rest = b[free] - a[np.ix_(free, fixed)] @ theta[fixed]
            target[free] = np.linalg.solve(a[np.ix_(free, free)], rest)
        step = target - theta
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(step > 0, (hi - theta) / step, np.where(step < 0, (lo - theta) / step, np.inf))
        room[fixed] = np.inf
        alpha = min(1.0, float(room.min()))
        theta = np.clip(theta + alpha * step, lo, hi)
        if alpha < 1.0:  # a free component met its bound: fixed there, exactly
            k = int(np.argmin(room))
            fixed[k], theta[k] = True, hi[k] if step[k] > 0 else lo[k]
            continue
        g = a @ theta - b
        inside = fixed & np.where(theta <= lo, g < 0.0, g > 0.0)
        if not inside.any():
            break
        fixed[int(np.argmax(np.abs(g) * inside))] = False
    return theta


class WindowFit:
    """Regularised least squares over the last ``window`` linearised intervals (module docstring).

    Entry e holds the residual r_e and the derivative P_e taken at theta_e; the fit minimises
    sum_e |r_e - P_e (theta - theta_e)|^2 + REGULARISATION |theta - prior|^2 within [lo, hi]
    (:func:`bounded_solve`)."""

    def __init__(self, window: int, prior: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 unobserved: tuple[np.ndarray, np.ndarray] | None = None) -> None:  # fmt: skip
        """``unobserved``: the bounds the fit keeps from the first solve that ends with theta[0] at
        hi[0] on ((b): the peak friction at its bound, a peak the intervals have not shown)."""
        self.window, self.prior, self.lo, self.hi, self.unobserved = window, prior, lo, hi, unobserved
        self.theta, self.score = prior.copy(), 0.0
        n = prior.size
        self.terms: deque = deque()  # per entry (P^T P, P^T c, c^T c) with c = r + P theta_e
        self.sums = [np.zeros((n, n)), np.zeros(n), 0.0]

    def add(self, r: np.ndarray, p: np.ndarray, at: np.ndarray | None = None) -> None:
        """One more entry: r and P taken at theta = ``at`` (None: this fit's own theta)."""
        c = r + p @ (self.theta if at is None else at)
        term = (p.T @ p, p.T @ c, float(c @ c))
        self.terms.append(term)
        self.sums = [s + t for s, t in zip(self.sums, term, strict=True)]
        if len(self.terms) > self.window:  # the oldest entry leaves the window
            old = self.terms.popleft()
            self.sums = [s - t for s, t in zip(self.sums, old, strict=True)]
        ptp, ptc, ctc = self.sums
        reg = REGULARISATION * np.eye(self.theta.size)
        a, b = ptp + reg, ptc + REGULARISATION * self.prior
        self.theta = bounded_solve(a, b, self.lo, self.hi)
        if self.unobserved is not None and self.theta[0] >= self.hi[0]:  # from now on within these
            (self.lo, self.hi), self.unobserved = self.unobserved, None
            self.theta = bounded_solve(a, b, self.lo, self.hi)
        theta = self.theta  # sum |c_e - P_e theta|^2, expanded
        fit = ctc - 2.0 * theta @ ptc + theta @ ptp @ theta
        self.score = float(max(fit, 0.0)) + REGULARISATION * float(np.sum((theta - self.prior) ** 2))
