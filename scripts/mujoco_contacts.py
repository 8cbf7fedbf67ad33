"""The wheels' contacts under a plan's own torques in MuJoCo: ``python scripts/mujoco_contacts.py fig5``.

The plan (a paper experiment, e.g. ``table3_2a``, or a stored run directory) is sampled as the closed
loop samples it and its held torques driven open loop in MuJoCo at the plan's own surface's mu
(``--timestep``: MuJoCo's time step).  After every MuJoCo step each wheel's contact force is read
(``mj_contactForce``); the script prints when a wheel first slides (its friction force at mu times
its normal force), the largest normal force of a wheel against its load at rest (m g / 2), the
chassis' largest rise, the smallest total normal force of the two wheels averaged over one held
interval against the robot's weight, and the end error.  docs/tracking.md ("Where MuJoCo's contact
is not Coulomb's") quotes it.  Run it after ``make reproduce`` (it reads the stored plan).
"""

from __future__ import annotations

import argparse
import math

import numpy as np

from slipplan.app.tracking_store import find_plan, load_plan
from slipplan.model.dynamics import output
from slipplan.tracking.loop import limited_problem
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.mujoco.plant import MujocoPlant
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.validation import InvalidValue

GRAVITY = 9.81
SLIDING = (
    0.999  # a contact (of more than 1 N) slides once its friction is this share of mu times its normal force
)


def wheel_forces(plant: MujocoPlant) -> list[tuple[float, float]]:
    """(normal, friction) force [N] of each wheel's contact in MuJoCo's current state."""
    import mujoco

    m, d, force, out = plant._m, plant._d, np.zeros(6), []
    wheels = {m.body(name).id for name in ("wheel1", "wheel2")}
    for i in range(d.ncon):
        if m.geom_bodyid[d.contact[i].geom2] in wheels:
            mujoco.mj_contactForce(m, d, i, force)
            out.append((float(force[0]), float(math.hypot(force[1], force[2]))))
    return out


def contacts(plant: MujocoPlant, x0: np.ndarray, torques: np.ndarray, sample_period: float) -> dict:
    """The module docstring's figures of ``torques`` held over ``sample_period`` each from ``x0``."""
    import mujoco

    plant.start(x0)
    steps, dt = plant.steps(sample_period), plant.options.timestep
    first_slide, largest, lowest = math.nan, 0.0, (math.inf, math.nan)
    for k, u in enumerate(torques):
        plant._d.ctrl[:] = u
        total = 0.0
        for _ in range(steps):
            mujoco.mj_step(plant._m, plant._d)
            plant.largest_lift = max(plant.largest_lift, plant._d.qpos[2] - plant.rest[2])
            forces = wheel_forces(plant)
            total += sum(n for n, _ in forces) / steps
            largest = max([largest, *(n for n, _ in forces)])
            sliding = any(n > 1.0 and f >= SLIDING * plant.friction * n for n, f in forces)
            if sliding and math.isnan(first_slide):
                first_slide = plant._d.time
        if total < lowest[0]:
            lowest = (total, (k + 1) * sample_period)
        plant.state()  # the heading unwound after each interval, as the plant's own step does
    return {"first_slide_s": first_slide, "largest_normal_n": largest, "lift_m": plant.largest_lift,
            "lowest_load_n": lowest[0], "lowest_load_at_s": lowest[1], "x_end": plant.state(),
            "dt": dt}  # fmt: skip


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
    weight = problem.model.robot.mass * GRAVITY
    miss = np.hypot(*(output(c["x_end"], problem.model.pack())[:2] - problem.target[:2]))
    slide = "no wheel slides"
    if not math.isnan(c["first_slide_s"]):
        slide = f"a wheel first slides at {c['first_slide_s']:.3f} s"
    print(
        f"{args.plan} at mu {plant.friction:.3f}, time step {c['dt']:g} s, T {reference.t[-1]:g} s: "
        f"{slide}; largest wheel normal force {c['largest_normal_n']:.0f} N (at rest {weight / 2:.1f} N); "
        f"largest lift {1000 * c['lift_m']:.2f} mm; smallest wheel load over an interval "
        f"{c['lowest_load_n']:.0f} N of {weight:.0f} N (the interval ending at "
        f"{c['lowest_load_at_s']:.2f} s); end error {miss:.4f} m"
    )


if __name__ == "__main__":
    main()
