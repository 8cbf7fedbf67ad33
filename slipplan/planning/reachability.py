"""A friction bound on what a plan can reach in time T.

The only horizontal forces on the platform are the wheels' slip reaction
forces, each at most mu_max F_Z (Eqs. 3-5: mu_Res <= the Burckhardt curve's
peak, and Eq. 5's factors only lower it).  So the axle midpoint accelerates at
most a_max = 2 mu_max F_Z / m, and from the speed |v0| it covers at most
|v0| T + a_max T^2 / 2 in T, whatever the torques.
"""

from __future__ import annotations

import math

import numpy as np

from slipplan.model.params import SlipModel


def max_acceleration(model: SlipModel) -> float:
    """a_max = 2 mu_max F_Z / m [m/s^2]."""
    return 2.0 * model.surface.peak_friction * model.normal_force / model.robot.mass


def reach_in_time(model: SlipModel, x0: np.ndarray, horizon: float) -> float:
    """The farthest distance [m] the axle midpoint can travel from x0 in ``horizon`` seconds."""
    speed = math.hypot(x0[5], x0[6])
    return speed * horizon + 0.5 * max_acceleration(model) * horizon**2


def out_of_reach(model: SlipModel, x0: np.ndarray, target: np.ndarray, horizon: float) -> str:
    """'' if the target position may be reachable, else a sentence saying why it is not."""
    distance = math.hypot(target[0] - x0[0], target[1] - x0[1])
    reach = reach_in_time(model, x0, horizon)
    if distance <= reach:
        return ""
    mu = model.surface.peak_friction
    a, v0 = max_acceleration(model), math.hypot(x0[5], x0[6])
    needed = (math.sqrt(v0 * v0 + 2.0 * a * distance) - v0) / a  # v0 T + a T^2 / 2 = distance
    return (
        f"The target is {distance:.3g} m away, but with friction mu <= {mu:.3g} on {model.surface.name} "
        f"the robot covers at most {reach:.3g} m in T = {horizon:g} s (acceleration <= "
        f"{a:.3g} m/s^2). Raise scenario.T (to at least ~{needed:.3g} s), move "
        "scenario.target closer, or pick a surface with more grip."
    )


def out_of_torque_reach(model: SlipModel, x0: np.ndarray, target: np.ndarray, horizon: float, limit: float):
    """'' if the target may be reachable with |u_i| <= ``limit``, else one sentence saying why not.

    From rest each wheel's traction impulse is at most its torque impulse / r (the wheel's own
    inertia only takes from it), so the platform accelerates at most 2 L / (m r) on average.
    """
    distance = math.hypot(target[0] - x0[0], target[1] - x0[1])
    a, v0 = 2.0 * limit / (model.robot.mass * model.robot.wheel_radius), math.hypot(x0[5], x0[6])
    reach = v0 * horizon + 0.5 * a * horizon**2
    if distance <= reach:
        return ""
    needed = limit * distance / reach  # the reach grows with L where v0 = 0
    return (
        f"The target is {distance:.3g} m away, but with |u_i| <= objective.torque_limit = {limit:g} N m "
        f"the robot covers at most {reach:.3g} m in T = {horizon:g} s (acceleration <= {a:.3g} m/s^2): "
        f"raise objective.torque_limit (to at least ~{needed:.3g} N m) or scenario.T."
    )
