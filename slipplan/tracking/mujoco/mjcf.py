"""The Pioneer 2DX in MJCF, written from the robot config (docs/tracking.md, field by field).

The chassis is the free body whose frame origin is the axle midpoint (x, y of slipplan's w), its
x axis forward and y axis to the left; wheel 1 (right) hangs at y = -l, wheel 2 (left) at +l, each
on a hinge about the chassis' y axis, so that a positive angle and a positive torque roll it
forward (rphi_i of w, u_i of Eq. 9).  Each wheel is a thin ellipsoid of radius r: one contact
point, which resists no yaw of its own.  A wheel's I_w about its axle is its own body's, a thin disc
of ``WHEEL_MASS`` (:func:`wheel_split`), plus the hinge's ``armature``, the rest: the inertia of the
geared motor's rotor as the wheel feels it, which adds to the wheel's inertia about its axle but
spins no body, so it exerts no gyroscopic moment on the turning chassis (a rotor spinning at N times
the wheel's speed has 1/N of the wheel's angular momentum for the same reflected inertia).  The
rear caster is a frictionless sphere (its priority makes its condim 1, no friction, the
contact's), and so is the front skid, ``SKID_GAP`` above the floor, which catches the chassis when
a braking torque pitches it forward.  The totals match slipplan's model: the mass m, the yaw
inertia I about the vertical through the centre of mass and each wheel's I_w about its axle (body
and armature).  The centre of mass lies at ground height, so that no acceleration moves load
between the wheels and the caster (slipplan's F_Z is constant), and ``caster_load`` of the
caster's distance behind the axle, so that the caster carries that share of the weight.
"""

from __future__ import annotations

from slipplan.model.robot import Robot
from slipplan.tracking.mujoco.options import MujocoOptions

WHEEL_MASS = 0.4  # kg of each wheel, part of m (the model's I_w does not follow from it)
WHEEL_HALF_WIDTH = 0.01  # m, the ellipsoid's semi-axis along the axle
CASTER_DISTANCE = 0.2  # m behind the axle
CASTER_RADIUS = 0.03  # m
SKID_DISTANCE = 0.2  # m ahead of the axle: the front skid (the bumper), frictionless too
SKID_GAP = 0.005  # m above the floor at rest: it carries load only when the chassis pitches forward
JOINTS = ("chassis", "wheel1", "wheel2")  # the free joint, then wheel 1 (right), wheel 2 (left)


def wheel_split(robot: Robot) -> tuple[float, float]:
    """(the wheel body's inertia about its axle, the hinge's armature) [kg m^2]: a thin disc of
    ``WHEEL_MASS`` and radius r (or all of I_w, where I_w is smaller), and the rest of I_w."""
    disc = min(robot.wheel_inertia, WHEEL_MASS * robot.wheel_radius**2 / 2.0)
    return disc, robot.wheel_inertia - disc


def chassis_inertial(robot: Robot, options: MujocoOptions) -> tuple[float, tuple, tuple]:
    """(mass, centre of mass in the chassis frame, diagonal inertia) of the chassis without its wheels.

    The whole robot's centre of mass is at (-caster_load d, 0, -r) (ground height); its yaw inertia
    about the vertical through it is I: the wheels' masses at (0, +-l, 0) and their bodies' inertia
    about the vertical (half a thin disc's about its axle, :func:`wheel_split`) are subtracted.
    """
    m, r, l = robot.mass, robot.wheel_radius, robot.half_axle
    mc = m - 2.0 * WHEEL_MASS
    com = (-options.caster_load * CASTER_DISTANCE, 0.0, -r)
    chassis_com = (m * com[0] / mc, 0.0, m * com[2] / mc)  # the wheels' centres are at x = z = 0
    wheels_yaw = 2.0 * (WHEEL_MASS * (l * l + com[0] ** 2) + wheel_split(robot)[0] / 2.0)
    izz = robot.inertia - wheels_yaw - mc * (chassis_com[0] - com[0]) ** 2
    if izz <= 0.0:
        raise ValueError(f"robot.inertia: {robot.inertia:g} kg m^2 is less than its wheels' share")
    return mc, chassis_com, (izz / 2.0, izz / 2.0, izz)


def pioneer_mjcf(robot: Robot, mu: float, options: MujocoOptions) -> str:
    """The MJCF document of ``robot`` on a floor of sliding friction ``mu``."""
    r, l = robot.wheel_radius, robot.half_axle
    disc, armature = wheel_split(robot)
    mc, (cx, _, cz), (ixx, iyy, izz) = chassis_inertial(robot, options)
    solimp = " ".join(map(repr, options.solimp))
    sol = f'solref="{options.solref[0]!r} {options.solref[1]!r}" solimp="{solimp}"'
    contact = f'condim="3" friction="{mu!r} 0 0" {sol}'
    wheels = "".join(
        f"""
      <body name="{name}" pos="0 {y!r} 0">
        <joint name="{name}" type="hinge" axis="0 1 0" armature="{armature!r}"/>
        <inertial pos="0 0 0" mass="{WHEEL_MASS!r}" diaginertia="{disc / 2!r} {disc!r} {disc / 2!r}"/>
        <geom type="ellipsoid" size="{r!r} {WHEEL_HALF_WIDTH!r} {r!r}" mass="0" {contact}/>
      </body>"""
        for name, y in (("wheel1", -l), ("wheel2", l))
    )
    return f"""<mujoco model="{robot.name}">
  <option timestep="{options.timestep!r}" cone="{options.cone}" impratio="{options.impratio!r}"/>
  <worldbody>
    <geom name="floor" type="plane" size="0 0 1" {contact}/>
    <body name="chassis" pos="0 0 {r!r}">
      <freejoint name="chassis"/>
      <inertial pos="{cx!r} 0 {cz!r}" mass="{mc!r}" diaginertia="{ixx!r} {iyy!r} {izz!r}"/>
      <geom name="caster" type="sphere" size="{CASTER_RADIUS!r}" mass="0" priority="1" condim="1"
            friction="0 0 0" {sol} pos="{-CASTER_DISTANCE!r} 0 {CASTER_RADIUS - r!r}"/>
      <geom name="skid" type="sphere" size="{CASTER_RADIUS!r}" mass="0" priority="1" condim="1"
            friction="0 0 0" {sol} pos="{SKID_DISTANCE!r} 0 {CASTER_RADIUS + SKID_GAP - r!r}"/>{wheels}
    </body>
  </worldbody>
  <actuator>
    <motor name="u1" joint="wheel1" gear="1"/>
    <motor name="u2" joint="wheel2" gear="1"/>
  </actuator>
</mujoco>
"""
