"""The Pioneer 2DX platform (Sect. 4 of Zadarnowska 2016).

Coordinates are w = (x, y, l*theta, r*phi1, r*phi2): the axle midpoint, the
heading scaled by the half axle length l, and the wheel rotation angles scaled
by the wheel radius r (wheel 1 is the right wheel, wheel 2 the left one).
"""

from __future__ import annotations

from dataclasses import dataclass

from slipplan.validation import check

STANDARD_GRAVITY = 9.81  # m/s^2, as in docs/model.md (F_Z = m g / 2)


@dataclass(frozen=True)
class Robot:
    """Geometric and inertial parameters of a two-wheeled platform.

    Attributes
    ----------
    half_axle : float
        l [m], half the distance between the wheels.
    wheel_radius : float
        r [m].
    mass : float
        m [kg], total mass, centre of mass at the axle midpoint.
    inertia : float
        I [kg m^2], moment of inertia of the robot about the vertical axis.
    wheel_inertia : float
        I_w [kg m^2], moment of inertia of each wheel about its axle.
    torque_limit : float
        [N m], the largest |u_i| each wheel's motor gives.  The default, 3 N m, lies above every
        stored paper plan's peak (0.75 N m) and the robust planner's plans of those tasks on every
        Table 2 surface (at most 2.6 N m), so it bounds a controller, not a plan.  Planning does not
        read it; a closed loop clips its torques to it (:func:`slipplan.tracking.loop.closed_loop`).
    """

    name: str
    half_axle: float
    wheel_radius: float
    mass: float
    inertia: float
    wheel_inertia: float
    torque_limit: float = 3.0

    def __post_init__(self) -> None:
        for field in ("half_axle", "wheel_radius", "mass", "inertia", "wheel_inertia", "torque_limit"):
            check(f"robot.{field}", getattr(self, field))

    @property
    def static_wheel_load(self) -> float:
        """F_Z = m g / 2 [N]: centre of mass at the axle midpoint (docs/model.md)."""
        return self.mass * STANDARD_GRAVITY / 2.0


#: Sect. 4: l = 0.163 m, r = 0.0825 m, m = 8.67 kg, I = 0.256 kg m^2, I_1 = I_2 = 0.02 kg m^2.
PIONEER_2DX = Robot(
    name="pioneer2dx",
    half_axle=0.163,
    wheel_radius=0.0825,
    mass=8.67,
    inertia=0.256,
    wheel_inertia=0.02,
)

ROBOTS = {PIONEER_2DX.name: PIONEER_2DX}
