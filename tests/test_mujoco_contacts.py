"""scripts/mujoco_contacts.py: the wheels' contact forces in MuJoCo, as docs/tracking.md quotes them."""

from __future__ import annotations

import dataclasses
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

from slipplan.model.params import SlipModel
from slipplan.model.robot import STANDARD_GRAVITY
from slipplan.model.surfaces import SURFACES

pytest.importorskip("mujoco")

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "mujoco_contacts.py"


def script():
    spec = importlib.util.spec_from_file_location("mujoco_contacts", SCRIPT)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_rolling_wheels_slide_never_and_carry_the_robots_weight():
    """Gentle equal torques on dry asphalt: no wheel slides, and the two carry m g between them."""
    from slipplan.tracking.mujoco.plant import MujocoPlant

    c = script().contacts(MujocoPlant(SlipModel()), np.zeros(10), np.full((10, 2), 0.2), 0.05)
    weight = SlipModel().robot.mass * STANDARD_GRAVITY
    assert math.isnan(c["first_slide_s"])
    assert c["lowest_load_n"] == pytest.approx(weight, rel=0.01)
    assert c["largest_normal_n"] == pytest.approx(weight / 2, rel=0.05)


def test_wheels_spun_on_snow_slide_at_once_and_strike_the_floor_with_many_times_the_weight():
    """3 N m on snow for 1 s: the wheels slide from the first interval, and while they hop their
    contacts strike the floor with more than twice the robot's weight."""
    from slipplan.tracking.mujoco.plant import MujocoPlant

    snow = MujocoPlant(dataclasses.replace(SlipModel(), surface=SURFACES["snow"]))
    c = script().contacts(snow, np.zeros(10), np.full((20, 2), 3.0), 0.05)
    assert c["first_slide_s"] <= 0.05
    assert c["largest_normal_n"] > 2 * SlipModel().robot.mass * STANDARD_GRAVITY


@pytest.mark.parametrize("u", [(3.0, 3.0), (3.0, -3.0)])
def test_where_the_slip_is_along_the_wheels_a_sliding_wheels_friction_opposes_its_slip_velocity(u):
    """Both wheels spun on snow, forward or against each other (a spin in place): each contact slips
    along its wheel only, and its friction force is within 0.5 deg of the slip velocity's opposite
    (a frame or sign error in the contact's slip velocity would put it near 180 deg)."""
    from slipplan.tracking.mujoco.plant import MujocoPlant

    snow = MujocoPlant(dataclasses.replace(SlipModel(), surface=SURFACES["snow"]))
    c = script().contacts(snow, np.zeros(10), np.tile(u, (20, 1)), 0.05)
    assert c["sliding_deviation_deg"] < 0.5


def test_the_deviation_of_a_friction_force_is_its_angle_from_the_slip_velocitys_opposite():
    deviation = script().deviation
    assert deviation(np.array([-1.0, 0.0]), np.array([2.0, 0.0])) == pytest.approx(0.0, abs=1e-6)
    assert deviation(np.array([0.0, 1.0]), np.array([2.0, 0.0])) == pytest.approx(90.0)
    assert deviation(np.array([1.0, 0.0]), np.array([2.0, 0.0])) == pytest.approx(180.0)


@pytest.mark.parametrize("args", [["fig99"], ["fig3", "--timestep", "nan"], ["fig3", "--timestep", "1"]])
def test_a_plan_that_is_not_there_or_a_bad_time_step_exits_2_with_its_name(args):
    """Neither needs a stored plan: the time step is checked before the plan is read."""
    import subprocess
    import sys

    run = subprocess.run([sys.executable, str(SCRIPT), *args], capture_output=True, text=True)
    assert run.returncode == 2
    assert ("plan:" if args == ["fig99"] else "truth.mujoco.timestep") in run.stderr
    assert "Traceback" not in run.stderr
