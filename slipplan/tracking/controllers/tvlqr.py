"""``tvlqr``: finite-horizon discrete-time LQR along the sampled reference.

The switched system linearised over each sample interval, dx_k+1 = A_k dx_k + B_k du_k
(:mod:`slipplan.tracking.reference`, exact from the variational equation), with the cost
sum_k dx_k^T Q dx_k + du_k^T R du_k + dx_N^T Q_T dx_N, gives the gains of the backward Riccati
recursion (:func:`gains`), computed once per reference.  The torque is
u_k = u_ref,k - K_k (x_measured - x_ref,j): exactly u_ref,k on the reference.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slipplan.tracking.reference import SampledReference
from slipplan.validation import Interval, check_fields

LABEL = "tvlqr"  # as the figures and tables print it
STATELESS = True  # control() depends on its arguments only: one Controller serves every closed loop
#: The allowed value of each setting (config key ``controller.<field>``).
BOUNDS = {
    "q_position": Interval(0.0, 1e12),
    "q_heading": Interval(0.0, 1e12),
    "q_velocity": Interval(0.0, 1e12),
    "q_wheel_speed": Interval(0.0, 1e12),
    "r": Interval(0.0, 1e12, lo_open=True),
    "terminal_factor": Interval(0.0, 1e12),
}


@dataclass(frozen=True)
class Settings:
    """The weights of Q = diag(q_position (x, y), q_heading (l theta), 0 (the wheel angles),
    q_velocity (x_dot, y_dot, l theta_dot), q_wheel_speed (r phi_dot)), R = r I and
    Q_T = terminal_factor Q.  The wheel angles are not weighted: slip moves them off the
    reference without moving the robot."""

    q_position: float = 1e4  # 1/m^2 (relative to r)
    q_heading: float = 1e4  # 1/m^2, on l theta
    q_velocity: float = 10.0  # s^2/m^2
    q_wheel_speed: float = 0.1  # s^2/m^2
    r: float = 1.0  # 1/(N m)^2
    terminal_factor: float = 100.0

    def __post_init__(self) -> None:
        check_fields("controller", self, BOUNDS)

    def weights(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Q, R and Q_T."""
        q = np.diag(
            [
                self.q_position,
                self.q_position,
                self.q_heading,
                0.0,
                0.0,
                self.q_velocity,
                self.q_velocity,
                self.q_velocity,
                self.q_wheel_speed,
                self.q_wheel_speed,
            ]
        )
        return q, self.r * np.eye(2), self.terminal_factor * q


def gains(a: np.ndarray, b: np.ndarray, q: np.ndarray, r: np.ndarray, q_terminal: np.ndarray) -> np.ndarray:
    """K_k of the finite-horizon LQR, shape (N, m, n), by the backward Riccati recursion.

    P_N = Q_T;  K_k = (R + B_k^T P_k+1 B_k)^-1 B_k^T P_k+1 A_k;  P_k = Q + A_k^T P_k+1 (A_k - B_k K_k).
    """
    n = a.shape[0]
    k_gain = np.empty((n, b.shape[2], a.shape[1]))
    p = q_terminal
    for k in range(n - 1, -1, -1):
        bp = b[k].T @ p
        k_gain[k] = np.linalg.solve(r + bp @ b[k], bp @ a[k])
        p = q + a[k].T @ p @ (a[k] - b[k] @ k_gain[k])
        p = 0.5 * (p + p.T)
    return k_gain


class Controller:
    def __init__(self, reference: SampledReference, settings: Settings = Settings()) -> None:
        self.reference = reference
        self.gains = gains(reference.A, reference.B, *settings.weights())

    def control(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        dx = x_measured - self.reference.x[j]
        return self.reference.u[k] - self.gains[k] @ dx
