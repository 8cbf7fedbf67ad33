"""Reachability by planning (``plannable``): the robust planner on a cell's true model, planned once per
mismatch and kept on disk; every controller driven on every cell (docs/tracking.md)."""

import dataclasses
import functools
import math

import numpy as np
import pytest

import slipplan.analysis.plannable as plannable
from slipplan.analysis.plannable import Memo
from slipplan.analysis.tracking import build_controllers, cell_rows, track_plan
from slipplan.app.plannable_store import DiskStore
from slipplan.app.track_matrix import plannability, track_spec
from slipplan.model.robot import PIONEER_2DX
from slipplan.planning.planner import plan
from slipplan.planning.reachability import reach_in_time
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_spec


@functools.cache
def stored(name: str):
    """(spec, lambda, summary row) of the paper's plan ``name``, as slipplan-track reads a stored run."""
    spec = paper_spec(name, "planner.stop_rule=first")
    result = plan(spec.problem, spec.options, n_output=0)
    summary = {"run_id": name, "experiment": name, "surface": spec.problem.model.surface.name,
               "final_error": result.final_error}  # fmt: skip
    return spec, result.lam, summary


OPEN_LOOP = {"open_loop": CONTROLLERS["open_loop"].Settings()}


@pytest.fixture
def counted(monkeypatch):
    """The number of robust planning runs, by counting the planner's calls."""
    calls = []

    def counting(*args, **kwargs):
        calls.append(args[0])
        return plan(*args, **kwargs)

    monkeypatch.setattr(plannable, "plan", counting)
    return calls


def test_the_nominal_cell_is_plannable_and_a_target_out_of_reach_is_not():
    spec, _, _ = stored("table3_2a")  # 5 m in 2 s
    memo = Memo()
    nominal = memo.columns(spec.problem, spec.options, Mismatch())
    assert nominal["plannable"] and nominal["plannable_status"] == "converged"
    assert nominal["plannable_error"] < spec.options.tol and nominal["plannable_peak_torque"] <= 3.0
    ice = memo.columns(spec.problem, spec.options, Mismatch(surface="ice"))
    assert not ice["plannable"] and ice["plannable_status"] == "infeasible" and ice["plannable_error"] > 4


def weak(spec, limit: float):
    """``spec``'s problem on a robot whose motors give ``limit`` N m."""
    robot = dataclasses.replace(PIONEER_2DX, torque_limit=limit)
    return dataclasses.replace(spec.problem, model=dataclasses.replace(spec.problem.model, robot=robot))


def test_a_plan_that_needs_more_torque_than_the_motors_give_is_not_plannable():
    spec, _, _ = stored("fig3")  # the robust plan peaks at ~0.75 N m; in this basis none below 0.62
    columns = Memo().columns(weak(spec, 0.5), spec.options, Mismatch())
    assert columns["plannable_peak_torque"] > 0.5 and not columns["plannable"]


def test_a_robust_run_past_the_limit_is_run_again_within_it_with_the_torque_limit_task(counted):
    spec, _, _ = stored("fig3")  # 0.75 N m without the task, 0.62 N m the least in its basis
    columns = Memo().columns(weak(spec, 0.7), spec.options, Mismatch())
    assert columns["plannable"] and columns["plannable_peak_torque"] <= 0.7
    assert len(counted) == 2 and [t.name for t in [counted[1].task]] == ["torque_limit"]


def test_the_disk_cache_is_read_not_planned_again_and_a_damaged_entry_is_planned_again(tmp_path, counted):
    spec, _, _ = stored("fig3")
    cells = [Mismatch(), Mismatch(mass_factor=1.1), Mismatch(surface="ice")]
    first = [Memo(DiskStore(tmp_path)).columns(spec.problem, spec.options, m) for m in cells]
    assert len(counted) == 3 and len(list(tmp_path.glob("*.json"))) == 3
    again = Memo(DiskStore(tmp_path))  # another process: a chunk of the matrix, or a resumed workflow
    assert [again.columns(spec.problem, spec.options, m) for m in cells] == first
    assert len(counted) == 3 and again.planned == 0
    damaged = sorted(tmp_path.glob("*.json"))[0]
    damaged.write_text(damaged.read_text()[:20])  # truncated
    assert [Memo(DiskStore(tmp_path)).columns(spec.problem, spec.options, m) for m in cells] == first
    assert len(counted) == 4 and not list(tmp_path.glob(".*.tmp"))


def test_the_noise_does_not_plan_again_each_mismatch_is_planned_once(tmp_path, counted):
    _, matrix = track_spec([])
    axes = dict(
        surfaces=("ice",), mass_factor=(1.1,), lateral_attenuation=(), c1_factor=(), contact_speed_eps=()
    )
    small = dataclasses.replace(matrix, controllers=("open_loop",), seeds=(1, 2), **axes)
    rows, _ = track_plan(*stored("fig3"), small, TrackingOptions(), OPEN_LOOP, memo=Memo())
    assert len(rows) == 3 * 3 and len(counted) == 3  # nominal, ice, mass x1.1; each noise-free + 2 seeds
    memo = plannability(str(tmp_path))
    track_plan(*stored("fig3"), small, TrackingOptions(), OPEN_LOOP, memo=memo)
    assert memo.planned == 3 and len(counted) == 6
    rows_again, _ = track_plan(
        *stored("fig3"), small, TrackingOptions(), OPEN_LOOP, memo=plannability(str(tmp_path))
    )
    assert len(counted) == 6 and [r["plannable"] for r in rows_again] == [r["plannable"] for r in rows]


def test_every_controller_is_driven_on_an_unplannable_cell_with_the_loops_own_status():
    spec, lam, _ = stored("table3_2a")
    ref = sample_plan(
        spec.problem, lam, 0.05, "corrected", tol=spec.options.tol, options=spec.options.simulation
    )
    names = ("open_loop", "tvlqr", "nmpc")
    factories = build_controllers(ref, {n: CONTROLLERS[n].Settings() for n in names})
    rows, loops = cell_rows(ref, Mismatch(surface="ice"), TrackingOptions(), factories)
    assert [r["controller"] for r in rows] == list(names) and len(loops) == len(names)
    assert all(r["status"] == "completed" and not r["reachable"] and not r["plannable"] for r in rows)
    plant = true_model(spec.problem.model, Mismatch(surface="ice"))
    gap = math.hypot(*(spec.problem.target[:2] - spec.problem.x0[:2])) - reach_in_time(
        plant, spec.problem.x0, 2.0
    )
    for row in rows:  # how close each ends, never closer than the friction bound lets it
        assert np.isfinite(row["position_error"]) and gap <= row["position_error"] < gap + 1.0
        assert row["peak_torque"] <= row["torque_limit"] == 3.0
    rows, _ = cell_rows(ref, Mismatch(mass_factor=1.1), TrackingOptions(), factories)
    assert all(r["plannable"] and r["reachable"] for r in rows)
