"""MuJoCo's state of the Pioneer <-> slipplan's x = (w, w_dot), w = (x, y, l theta, r phi1, r phi2).

qpos = (x, y, z, quaternion w x y z of the chassis, phi1, phi2) and qvel = (linear velocity of the
axle midpoint in the world frame, angular velocity in the chassis frame, phi1_dot, phi2_dot):
a free joint and the two wheel hinges (:mod:`slipplan.tracking.mujoco.mjcf`).  theta is the
heading of the chassis' x axis in the floor plane, unwound next to a given heading (MuJoCo's
quaternion forgets the turns); theta_dot the vertical component of the angular velocity.  The
reverse sets the planar part on the robot's settled height and pitch (``rest``), so the two maps
round-trip.
"""

from __future__ import annotations

import math

import numpy as np

N_QPOS, N_QVEL = 9, 8


def rotation(q: np.ndarray) -> np.ndarray:
    """The rotation matrix of the unit quaternion q = (w, x, y, z)."""
    w, x, y, z = q
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def quaternion_product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The Hamilton product a b of quaternions (w, x, y, z)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return np.array(
        [
            aw * bw - ax * bx - ay * by - az * bz,
            aw * bx + ax * bw + ay * bz - az * by,
            aw * by - ax * bz + ay * bw + az * bx,
            aw * bz + ax * by - ay * bx + az * bw,
        ]
    )


def to_x(qpos, qvel, half_axle: float, radius: float, theta_near: float = 0.0) -> np.ndarray:
    """slipplan's x of MuJoCo's (qpos, qvel); theta is the heading's turn nearest ``theta_near``."""
    rot = rotation(qpos[3:7])
    heading = math.atan2(rot[1, 0], rot[0, 0])
    theta = theta_near + math.remainder(heading - theta_near, 2.0 * math.pi)
    omega_z = float(rot[2] @ qvel[3:6])  # the vertical component of the world angular velocity
    w = (qpos[0], qpos[1], half_axle * theta, radius * qpos[7], radius * qpos[8])
    w_dot = (qvel[0], qvel[1], half_axle * omega_z, radius * qvel[6], radius * qvel[7])
    return np.array([*w, *w_dot], dtype=float)


def from_x(x, half_axle: float, radius: float, rest: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(qpos, qvel) of slipplan's x, on ``rest``'s height and tilt (a qpos of the robot at rest at
    heading 0): the planar motion only, no vertical, roll or pitch velocity."""
    theta = x[2] / half_axle
    yaw = np.array([math.cos(theta / 2.0), 0.0, 0.0, math.sin(theta / 2.0)])
    quat = quaternion_product(yaw, rest[3:7])
    qpos = np.array([x[0], x[1], rest[2], *quat, x[3] / radius, x[4] / radius])
    omega_local = rotation(quat).T @ np.array([0.0, 0.0, x[7] / half_axle])
    qvel = np.array([x[5], x[6], 0.0, *omega_local, x[8] / radius, x[9] / radius])
    return qpos, qvel
