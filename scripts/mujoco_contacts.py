"""The wheels' contacts under a plan's own torques in MuJoCo: ``python scripts/mujoco_contacts.py fig5``.

The plan (a paper experiment, e.g. ``table3_2a``, or a stored run directory) is sampled as the closed
loop samples it and its held torques driven open loop in MuJoCo at the plan's own surface's mu
(``--timestep``: MuJoCo's time step).  After every MuJoCo step each wheel's contact force is read
(``mj_contactForce``); the script prints when a wheel first slides (its friction force at mu times
its normal force), the median angle between a sliding wheel's friction force and the opposite of
its contact point's velocity over the floor (Coulomb's friction opposes it: 0), the largest normal
force of a wheel against its load at rest (m g / 2), the chassis' largest rise, the smallest total
normal force of the two wheels averaged over one held interval against the robot's weight, and
the end error.  docs/tracking.md ("Where MuJoCo's contact
is not Coulomb's") quotes it.  Run it after ``make reproduce`` (it reads the stored plan).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from slipplan.app.tracking_store import find_plan, load_plan
from slipplan.model.dynamics import constraint_velocities, output
from slipplan.model.params import P_HALF_AXLE
from slipplan.model.robot import STANDARD_GRAVITY
from slipplan.tracking.loop import limited_problem
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.mujoco.plant import MujocoPlant
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.validation import InvalidValue

#: a contact (of more than 1 N) slides once its friction is this share of mu times its normal force
SLIDING = 0.999


def wheel_forces(plant: MujocoPlant) -> list[tuple[int, float, np.ndarray]]:
    """(wheel 0 or 1, normal force [N], friction force on the wheel in the world's (x, y) [N]) of each
    wheel's contact in MuJoCo's current state."""
    import mujoco

    m, d, force, out = plant._m, plant._d, np.zeros(6), []
    wheels = {m.body(name).id: i for i, name in enumerate(("wheel1", "wheel2"))}
    for i in range(d.ncon):
        wheel = wheels.get(int(m.geom_bodyid[d.contact[i].geom2]))
        if wheel is not None:
            mujoco.mj_contactForce(m, d, i, force)
            frame = d.contact[i].frame.reshape(3, 3)  # rows: the normal, then the two tangents
            out.append((wheel, float(force[0]), (force[1] * frame[1] + force[2] * frame[2])[:2]))
    return out


def slip_velocity(x: np.ndarray, wheel: int, p: np.ndarray) -> np.ndarray:
    """The world (x, y) velocity of wheel ``wheel``'s contact point over the floor in slipplan's state
    x: its longitudinal and the lateral constraint velocity (Eq. 48) along the wheel's axes."""
    lateral, *longitudinal = constraint_velocities(x, p)
    theta = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(theta), math.sin(theta)
    return longitudinal[wheel] * np.array([c, s]) + lateral * np.array([s, -c])  # forward, right


def deviation(friction: np.ndarray, slip: np.ndarray) -> float:
    """The angle [deg] between a friction force and the opposite of its contact's slip velocity
    (Coulomb's: 0)."""
    cos = -(friction @ slip) / (np.linalg.norm(friction) * np.linalg.norm(slip))
    return math.degrees(math.acos(min(1.0, max(-1.0, cos))))


def contacts(plant: MujocoPlant, x0: np.ndarray, torques: np.ndarray, sample_period: float) -> dict:
    """The module docstring's figures of ``torques`` held over ``sample_period`` each from ``x0``."""
    import mujoco

    plant.start(x0)
    steps, dt = plant.steps(sample_period), plant.options.timestep
    first_slide, largest, lowest, angles = math.nan, 0.0, (math.inf, math.nan), []
    limit = SLIDING * plant.friction
    for k, u in enumerate(torques):
        plant._d.ctrl[:] = u
        total = 0.0
        for _ in range(steps):
            mujoco.mj_step(plant._m, plant._d)
            plant.largest_lift = max(plant.largest_lift, plant._d.qpos[2] - plant.rest[2])
            forces, x = wheel_forces(plant), plant.state()
            total += sum(n for _, n, _ in forces) / steps
            largest = max([largest, *(n for _, n, _ in forces)])
            sliding = [(i, f) for i, n, f in forces if n > 1.0 and np.linalg.norm(f) >= limit * n]
            angles += [deviation(f, slip_velocity(x, i, plant._p)) for i, f in sliding]
            if sliding and math.isnan(first_slide):
                first_slide = plant._d.time
        if total < lowest[0]:
            lowest = (total, (k + 1) * sample_period)
    return {"first_slide_s": first_slide, "largest_normal_n": largest, "lift_m": plant.largest_lift,
            "lowest_load_n": lowest[0], "lowest_load_at_s": lowest[1], "x_end": plant.state(),
            "dt": dt, "sliding_deviation_deg": float(np.median(angles)) if angles else math.nan}  # fmt: skip


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("plan", help="a paper experiment (fig5, table3_2a, ...) or a stored run directory")
    parser.add_argument("--timestep", type=float, default=MujocoOptions().timestep, help="MuJoCo's step [s]")
    args = parser.parse_args()
    try:
        mujoco_options = MujocoOptions(timestep=args.timestep)  # a bad one is told before the plan is read
        spec, lam, _ = load_plan(find_plan(args.plan))
        problem, options = spec.problem, TrackingOptions()
        reference = sample_plan(limited_problem(problem, options), lam, options.sample_period, options.hold)
        plant = MujocoPlant(problem.model, mujoco_options)
        c = contacts(plant, problem.x0, reference.u, options.sample_period)
    except InvalidValue as error:  # a plan that is not there, a time step that does not divide Ts
        parser.error(str(error))
    weight = problem.model.robot.mass * STANDARD_GRAVITY
    miss = np.hypot(*(output(c["x_end"], problem.model.pack())[:2] - problem.target[:2]))
    slide = "no wheel slides"
    if not math.isnan(c["first_slide_s"]):
        off = c["sliding_deviation_deg"]
        slide = (f"a wheel first slides at {c['first_slide_s']:.3f} s; a sliding wheel's friction force "
                 f"is {off:.1f} deg off its slip velocity's opposite (median)")  # fmt: skip
    print(
        f"{args.plan} at mu {plant.friction:.3f}, time step {c['dt']:g} s, T {reference.t[-1]:g} s: "
        f"{slide}; largest wheel normal force {c['largest_normal_n']:.0f} N (at rest {weight / 2:.1f} N); "
        f"largest lift {1000 * c['lift_m']:.2f} mm; smallest wheel load over an interval "
        f"{c['lowest_load_n']:.0f} N of {weight:.0f} N (the interval ending at "
        f"{c['lowest_load_at_s']:.2f} s); end error {miss:.4f} m"
    )


if __name__ == "__main__":
    main()
