"""Closed loop on a plan with discs (obstacle_park): re-plans, nmpc steps and trials keep the margin."""

import functools

import numpy as np
import pytest

from slipplan.analysis.plannable import Memo, plannable_key, planning_run
from slipplan.model.dynamics import output
from slipplan.planning import plan
from slipplan.planning.objectives import EnergyTask
from slipplan.planning.obstacles import ObstacleTask, penalty
from slipplan.planning.stack import TaskStack
from slipplan.planning.torque import TorqueLimitTask
from slipplan.tracking.constraints import clearance, clearing_step, constraint_task
from slipplan.tracking.controllers import CONTROLLERS, learning
from slipplan.tracking.limits import clearance_rows
from slipplan.tracking.loop import closed_loop, limited_problem
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_spec

TS = 0.05
DISC, MARGIN = (2.5, -0.6, 0.3), 0.05  # conf/experiment/obstacle_park.yaml
ANOTHER_SURFACE = "cobblestones_dry"  # where the robust planner finds a plan around the disc


@functools.cache
def park():
    """obstacle_park's stored spec and its plan, sampled as the closed loop drives it."""
    spec = paper_spec("obstacle_park")
    lam = plan(spec.problem, spec.options, n_output=0).lam
    return spec, sample_plan(spec.problem, lam, TS, tol=spec.options.tol, options=spec.options.simulation)


def margin_kept(loop) -> float:
    """min over the closed loop's samples of |(x, y) - c| - r - margin, computed here."""
    return float(np.min(np.hypot(loop.x[:, 0] - DISC[0], loop.x[:, 1] - DISC[1])) - DISC[2] - MARGIN)


def end_miss(loop, reference, truth) -> float:
    y = output(loop.x[-1], truth.pack())
    return float(np.hypot(*(y[:2] - reference.problem.target[:2])))


MISMATCHES = [Mismatch(mass_factor=0.9), Mismatch(mass_factor=1.1), Mismatch(surface=ANOTHER_SURFACE)]


@pytest.mark.parametrize("mismatch", MISMATCHES, ids=["mass x0.9", "mass x1.1", ANOTHER_SURFACE])
def test_on_obstacle_park_the_learning_controller_keeps_the_margin_at_every_sample_and_ends_within_2_cm(
    mismatch,
):
    _, reference = park()
    truth = true_model(reference.problem.model, mismatch)
    loop = closed_loop(reference, learning.Controller(reference), truth, TrackingOptions())
    assert margin_kept(loop) >= 0.0
    assert clearance(loop.x[:, :2], reference.problem.task) == pytest.approx(margin_kept(loop), abs=1e-12)
    assert end_miss(loop, reference, truth) < 0.02


def test_the_other_surface_of_the_obstacle_park_closed_loop_test_is_plannable_around_the_disc():
    spec, _ = park()
    assert Memo().columns(spec.problem, spec.options, Mismatch(surface=ANOTHER_SURFACE))["plannable"]


@pytest.mark.parametrize("mismatch", MISMATCHES[::2], ids=["mass x0.9", ANOTHER_SURFACE])
def test_on_obstacle_park_the_plan_driven_open_loop_enters_the_discs_margin(mismatch):
    """What the closed loop is for: without feedback the mismatched robot cuts into the margin."""
    _, reference = park()
    truth = true_model(reference.problem.model, mismatch)
    loop = closed_loop(reference, CONTROLLERS["open_loop"].Controller(reference), truth, TrackingOptions())
    assert margin_kept(loop) < 0.0


def test_adaptive_nmpcs_steps_keep_the_obstacle_park_margin_on_another_surface():
    """Its terminal steps alone carried the path 0.21 m into the margin there."""
    _, reference = park()
    truth = true_model(reference.problem.model, Mismatch(surface=ANOTHER_SURFACE))
    module = CONTROLLERS["adaptive_nmpc"]
    loop = closed_loop(reference, module.Controller(reference, module.Settings()), truth, TrackingOptions())
    assert margin_kept(loop) >= 0.0


@pytest.mark.parametrize("name", ["nmpc", "adaptive_nmpc"])
def test_under_a_torque_limit_below_the_plans_peak_nmpcs_steps_keep_the_margin_and_are_never_clipped(name):
    """obstacle_park's plan peaks at 0.72 N m: at 0.7 N m with the mass 10 % up the obstacle step
    alone would pass the limit, and the bounded step keeps the discs' clearances as constraints
    (without them nmpc ended 0.16 m inside the margin, adaptive_nmpc 0.28 m)."""
    spec, _ = park()
    problem = limited_problem(spec.problem, TrackingOptions(torque_limit=0.7))
    lam = plan(spec.problem, spec.options, n_output=0).lam
    reference = sample_plan(problem, lam, TS, tol=spec.options.tol, options=spec.options.simulation)
    truth = true_model(reference.problem.model, Mismatch(mass_factor=1.1))
    module = CONTROLLERS[name]
    loop = closed_loop(reference, module.Controller(reference, module.Settings()), truth, TrackingOptions())
    assert loop.torque_limit == 0.7 and not loop.saturated.any()
    assert margin_kept(loop) >= 0.0 and end_miss(loop, reference, truth) < 0.025


def test_the_clearance_rows_are_the_linearised_clearances_of_the_points_near_a_disc():
    rng = np.random.default_rng(3)
    xy = np.array([[2.5, -0.2], [2.9, -0.6], [5.0, 5.0]])  # 0.1 m and 0.1 m from the disc; far
    j_xy, d = rng.normal(size=(3, 2, 4)), 1e-6 * rng.normal(size=4)
    g, b = clearance_rows(xy, j_xy, np.array([DISC]), MARGIN + 0.01)
    assert g.shape == (2, 4) and np.allclose(b, MARGIN + 0.01 - 0.1)
    moved = xy[:2] + np.einsum("nis,s->ni", j_xy[:2], d)
    exact = np.hypot(moved[:, 0] - DISC[0], moved[:, 1] - DISC[1]) - DISC[2]
    np.testing.assert_allclose(g @ d, exact - 0.1, rtol=1e-4, atol=1e-12)


def test_the_obstacle_row_on_predicted_samples_matches_central_finite_differences():
    rng = np.random.default_rng(3)
    task = ObstacleTask([list(DISC), [1.0, 0.4, 0.2]], MARGIN)
    a, b = rng.normal(scale=0.2, size=(40, 2, 6)), np.linspace([2.0, -0.3], [3.0, -0.2], 40)
    lam = rng.normal(scale=0.3, size=6)
    weights = np.full(40, TS)  # nmpc's: one sample period per predicted sample

    def value(lam):
        return penalty(np.einsum("nis,s->ni", a, lam) + b, a, task.obstacles, task.margin, weights)[0]

    v, row = penalty(np.einsum("nis,s->ni", a, lam) + b, a, task.obstacles, task.margin, weights)
    assert v > 0
    h = 1e-6
    fd = np.array([(value(lam + h * e) - value(lam - h * e)) / (2 * h) for e in np.eye(6)])
    np.testing.assert_allclose(row, fd, rtol=1e-5, atol=1e-10)


def test_a_replan_carries_the_plans_constraint_tasks_and_not_its_energy_or_slip():
    discs, limit = ObstacleTask([list(DISC)], MARGIN), TorqueLimitTask(2.0)
    assert constraint_task(None) is None
    assert constraint_task(EnergyTask()) is None
    assert constraint_task(discs) is discs
    kept = constraint_task(TaskStack([discs, EnergyTask(), limit], [1.0, 0.01, 0.5]))
    assert [t.name for t in kept.tasks] == ["obstacles", "torque_limit"] and kept.decays == [1.0, 0.5]


def test_the_min_clearance_of_a_path_without_discs_is_nan():
    assert np.isnan(clearance(np.zeros((3, 2)), None))
    assert np.isnan(clearance(np.zeros((3, 2)), ObstacleTask([], MARGIN)))


def test_plannability_of_a_plan_with_discs_is_planned_with_them():
    spec, _ = park()
    run, options = planning_run(spec.problem, spec.options, Mismatch())
    assert isinstance(run.task, ObstacleTask) and options.for_task(run.task).decay[1] == run.task.decay
    plain = planning_run(spec.problem.__class__(*[getattr(spec.problem, f) for f in ("model", "x0", "target",
                         "basis", "lambda0")]), spec.options, Mismatch())  # fmt: skip
    assert plain[0].task is None and plannable_key(*plain) != plannable_key(run, options)


def test_the_clearing_step_clears_the_obstacle_penalty_to_first_order_without_moving_the_end_point():
    rng = np.random.default_rng(5)
    j1, row, step = rng.normal(size=(3, 10)), rng.normal(size=10), 0.01 * rng.normal(size=10)
    null = np.eye(10) - np.linalg.pinv(j1) @ j1
    value = 0.3
    d = clearing_step(value, row, null, step)
    assert row @ d == pytest.approx(-(value + row @ step), rel=1e-10)
    np.testing.assert_allclose(j1 @ d, 0.0, atol=1e-12)
    assert not clearing_step(0.0, row, null, step).any()  # nothing to clear
    assert not clearing_step(value, j1[0], null, step).any()  # 1J in the span of J1: no room


@pytest.mark.parametrize(
    ("experiment", "disc"), [("fig5", [0.92, 0.58, 0.25]), ("table3_1a", [1.06, -0.05, 0.25])]
)
def test_a_disc_put_on_another_paper_plans_path_is_kept_in_closed_loop_with_the_mass_10_percent_up(
    experiment, disc
):
    """A placement off the examples (docs/tracking.md): planned around, then driven by the default."""
    spec = paper_spec(experiment, "objective=obstacles", "planner.decay=[0.5,null]",
                      f"scenario.obstacles=[{disc}]".replace(" ", ""))  # fmt: skip
    lam = plan(spec.problem, spec.options, n_output=0).lam
    reference = sample_plan(spec.problem, lam, TS, tol=spec.options.tol, options=spec.options.simulation)
    truth = true_model(reference.problem.model, Mismatch(mass_factor=1.1))
    loop = closed_loop(reference, learning.Controller(reference), truth, TrackingOptions())
    assert clearance(loop.x[:, :2], reference.problem.task) >= 0.0
    assert end_miss(loop, reference, truth) < 0.02
