"""Finite actuators: the robot's ``torque_limit``, a config key that renames no stored run, and a closed
loop that never applies more (docs/tracking.md)."""

import dataclasses
import functools

import numpy as np
import pytest
from omegaconf import OmegaConf

from slipplan.analysis.tracking import loop_metrics
from slipplan.app.compose import compose_run
from slipplan.app.config import run_config, run_id, run_id_of, to_run_spec
from slipplan.model.robot import PIONEER_2DX
from slipplan.planning.planner import plan
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.loop import closed_loop, torque_limit
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_problem


@functools.cache
def reference(name: str):
    problem, options = paper_problem(name)
    result = plan(problem, options, n_output=0)
    assert result.converged
    return sample_plan(problem, result.lam, 0.05, "corrected", tol=options.tol, options=options.simulation)


def test_the_robot_has_a_torque_limit_of_3_nm_checked_like_its_other_fields():
    assert PIONEER_2DX.torque_limit == 3.0
    for bad in (0.0, -1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match=r"^robot.torque_limit: must be"):
            dataclasses.replace(PIONEER_2DX, torque_limit=bad)
    spec = to_run_spec(compose_run(["experiment=fig3", "robot.torque_limit=2.5"]))
    assert spec.problem.model.robot.torque_limit == 2.5
    assert run_config(compose_run(["experiment=fig3"]))["robot"]["torque_limit"] == 3.0


def test_the_torque_limit_key_at_its_default_renames_no_run_and_another_value_does():
    cfg = compose_run(["experiment=fig3"])
    before = run_config(cfg)
    del before["robot"]["torque_limit"]  # the config a run stored before the key existed
    same = run_id(compose_run(["experiment=fig3", "robot.torque_limit=3"]))
    assert run_id(cfg) == run_id_of(before) == same
    assert run_id(cfg) == "fig3-asphalt_dry-none-p2-1f6b444de2"  # results/runs/ of the paper's Fig. 3
    assert run_id(cfg) != run_id(compose_run(["experiment=fig3", "robot.torque_limit=5"]))
    stored = to_run_spec(OmegaConf.create(before))  # a stored config.yaml without the key reads as 3
    assert stored.problem.model.robot.torque_limit == 3.0 and stored.run_id == run_id(cfg)


def test_the_limit_in_force_is_the_robots_or_the_tracking_keys_whichever_is_smaller():
    ref = reference("fig3")
    assert torque_limit(ref, TrackingOptions()) == 3.0
    assert torque_limit(ref, TrackingOptions(torque_limit=10.0)) == 3.0
    assert torque_limit(ref, TrackingOptions(torque_limit=0.2)) == 0.2
    weak = dataclasses.replace(ref.problem.model, robot=dataclasses.replace(PIONEER_2DX, torque_limit=0.1))
    weak_ref = dataclasses.replace(ref, problem=dataclasses.replace(ref.problem, model=weak))
    assert torque_limit(weak_ref, TrackingOptions(torque_limit=0.2)) == 0.1


def test_adaptive_nmpc_on_ice_plans_within_the_torque_limit_and_is_never_clipped():
    ref = reference("table3_1b")  # on ice its unbounded steps asked for ~5e6 N m
    plant = true_model(ref.problem.model, Mismatch(surface="ice"))
    module = CONTROLLERS["adaptive_nmpc"]
    loop = closed_loop(ref, module.Controller(ref, module.Settings()), plant, TrackingOptions())
    assert loop.torque_limit == 3.0 and 0.999 * 3.0 <= np.max(np.abs(loop.u)) <= 3.0
    assert not loop.saturated.any()


def test_a_torque_past_the_limit_is_clipped_and_each_clipped_sample_counted():
    ref = reference("table3_1b")  # tvlqr's corrections on ice pass 3 N m
    plant = true_model(ref.problem.model, Mismatch(surface="ice"))
    loop = closed_loop(ref, CONTROLLERS["tvlqr"].Controller(ref), plant, TrackingOptions())
    assert loop.torque_limit == 3.0 and np.max(np.abs(loop.u)) <= 3.0
    assert loop.saturated.any() and np.array_equal(loop.saturated, np.any(np.abs(loop.u) == 3.0, axis=1))
    row = loop_metrics(ref, loop, plant.pack())
    assert row["peak_torque"] == 3.0 and row["torque_limit"] == 3.0
    assert row["saturated_share"] == pytest.approx(np.mean(loop.saturated))
    assert row["saturated_s"] == pytest.approx(np.count_nonzero(loop.saturated) * 0.05)
