"""The actuator task 1S_u: each wheel's torque within a limit, |u_i(t)| <= L (Sect. 3).

The task map is a C^1 penalty of the excess,

    1K = int_0^T sum_i 1/2 (|u_i(t)| - L)_+^2 dt,    u = Ps(t) lambda (Eq. 12),

with the row 1J = int sum_i (|u_i| - L)_+ sign(u_i) dU_i/dlambda dt.  u is linear in lambda and
needs no simulation: both are trapezoid sums on a uniform grid of :data:`SAMPLES` points on [0, T]
(a basis of order p <= 20 has its highest harmonic p 2 pi / T: 100 nodes per period at p = 20),
and 1J is the exact derivative of that sum.  The task aims at L (1 - AIM_SHARE) so that the
constraint it serves, |u_i| <= L at every integrator step and sample of the re-simulated plan
(:meth:`TorqueLimitTask.check`), is met with room between the nodes.
"""

from __future__ import annotations

import numpy as np

from slipplan.planning.constraint import Check, path_points
from slipplan.validation import check

SAMPLES = 2001
AIM_SHARE = 0.01  # the penalty starts at 99 % of the limit


class TorqueLimitTask:
    """1S_u with the limit ``limit`` [N m] on each wheel."""

    name = "torque_limit"
    decay = 1.0  # gamma1: 1K shrinks by about half per step (the penalty is quadratic)
    samples = 0  # u needs no samples of the simulation

    def __init__(self, limit: float = 3.0) -> None:
        self.limit = check("objective.torque_limit", limit)

    def value_and_jacobian(self, sim, basis, lam):
        t = np.linspace(0.0, basis.horizon, SAMPLES)
        rows = basis.rows(t)  # P(t), (n, 2p + 1)
        u = rows @ np.asarray(lam).reshape(basis.n_inputs, basis.n_per_input).T
        excess = np.maximum(np.abs(u) - self.limit * (1.0 - AIM_SHARE), 0.0)
        w = np.full(SAMPLES, basis.horizon / (SAMPLES - 1))
        w[[0, -1]] *= 0.5
        value = float(w @ (0.5 * excess**2).sum(axis=1))
        row = ((w[:, None] * excess * np.sign(u)).T @ rows).reshape(-1)  # (m, 2p + 1) -> (s,)
        return value, row

    def check(self, sim, basis, lam) -> Check:
        """The largest |u_i| over the integrator's steps, the samples and the task's grid."""
        t = _check_times(sim, basis)
        u = np.abs(basis.controls(t, lam))
        j, i = np.unravel_index(int(np.argmax(u)), u.shape)
        return Check(self.name, float(u[j, i]), self.limit, float(t[j]), f"wheel {i + 1}", lower=False)


def peak_torque(sim, basis, lam) -> float:
    """max_i,t |u_i(t)| [N m] where :meth:`TorqueLimitTask.check` looks (the summary's ``peak_torque``)."""
    return float(np.abs(basis.controls(_check_times(sim, basis), lam)).max())


def _check_times(sim, basis) -> np.ndarray:
    """The simulation's integrator steps and samples and the task's grid, in time order."""
    return np.union1d(path_points(sim)[0], np.linspace(0.0, basis.horizon, SAMPLES))
