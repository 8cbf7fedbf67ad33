"""``backstepping``: a kinematic (Kanayama-type) tracker with a wheel-speed loop, which ignores slip.

The classical baseline.  The pose error in the robot frame, from the reference's pose at the
measured sample,

    e_x = cos th (x_r - x) + sin th (y_r - y),  e_y = -sin th (x_r - x) + cos th (y_r - y),
    e_th = th_r - th,

gives the velocity commands of Kanayama et al. (1990),
v_c = v_r cos e_th + k_x e_x and w_c = w_r + v_r (k_y e_y + k_theta sin e_th).  Assuming rolling
without slip, they become wheel-speed corrections d(r phi_dot_1,2) = (v_c - v_r) +- l (w_c - w_r),
and the torque-level backstepping step drives each wheel speed to the reference's plus that
correction: u_i = u_ref,i + (I_w / r) k_wheel (r phi_dot_ref,i + d_i - r phi_dot_i).  On the
reference every correction is zero.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from slipplan.model.params import P_HALF_AXLE, P_RADIUS, P_WHEEL_INERTIA
from slipplan.tracking.reference import SampledReference
from slipplan.validation import Interval, check_fields

LABEL = "backstepping"  # as the figures and tables print it
STATELESS = True  # control() depends on its arguments only: one Controller serves every closed loop
#: The allowed value of each setting (config key ``controller.<field>``).
BOUNDS = {
    "k_x": Interval(0.0, 1e4),  # 1/s
    "k_y": Interval(0.0, 1e4),  # 1/m^2
    "k_theta": Interval(0.0, 1e4),  # 1/m
    "k_wheel": Interval(0.0, 1e4),  # 1/s
}


@dataclass(frozen=True)
class Settings:
    """Kanayama's gains and the wheel-speed loop's rate."""

    k_x: float = 2.0  # 1/s
    k_y: float = 4.0  # 1/m^2
    k_theta: float = 3.0  # 1/m
    k_wheel: float = 20.0  # 1/s

    def __post_init__(self) -> None:
        check_fields("controller", self, BOUNDS)


def pose_error(reference_state: np.ndarray, x: np.ndarray, half_axle: float) -> tuple[float, float, float]:
    """(e_x, e_y, e_th): the reference pose relative to the robot's, in the robot frame."""
    th = x[2] / half_axle
    dx, dy = reference_state[0] - x[0], reference_state[1] - x[1]
    c, s = math.cos(th), math.sin(th)
    return c * dx + s * dy, -s * dx + c * dy, math.remainder(reference_state[2] / half_axle - th, 2 * math.pi)


class Controller:
    def __init__(self, reference: SampledReference, settings: Settings = Settings()) -> None:
        self.reference, self.settings = reference, settings
        p = reference.problem.model.pack()
        self.half_axle = p[P_HALF_AXLE]
        self.speed_gain = p[P_WHEEL_INERTIA] / p[P_RADIUS] * settings.k_wheel

    def control(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        ref, s, l = self.reference.x[j], self.settings, self.half_axle
        e_x, e_y, e_th = pose_error(ref, x_measured, l)
        th_r = ref[2] / l
        v_r = math.cos(th_r) * ref[5] + math.sin(th_r) * ref[6]
        dv = v_r * math.cos(e_th) + s.k_x * e_x - v_r
        dw = v_r * (s.k_y * e_y + s.k_theta * math.sin(e_th))
        wheel_command = ref[8:10] + np.array([dv + l * dw, dv - l * dw])
        return self.reference.u[k] + self.speed_gain * (wheel_command - x_measured[8:10])
