"""The learning tracker: online identification, re-planning on what was learned, learning across trials."""

import dataclasses
import math

import numpy as np
import pytest

from slipplan.model.dynamics import output
from slipplan.model.surfaces import SURFACES
from slipplan.planning import plan
from slipplan.planning.objectives import EnergyTask
from slipplan.planning.obstacles import ObstacleTask
from slipplan.planning.problem import PlannerOptions
from slipplan.planning.stack import TaskStack
from slipplan.planning.torque import TorqueLimitTask
from slipplan.tracking import replan as replanning
from slipplan.tracking.constraints import with_torque_limit
from slipplan.tracking.controllers import CONTROLLERS, learning, open_loop
from slipplan.tracking.fit import REGULARISATION, bounded_solve
from slipplan.tracking.identification import Identifier, Interval
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.trials import end_error, next_reference, trial_loops
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_problem

TS = 0.05


@pytest.fixture(scope="module")
def fig3_reference(fig3, fig3_options):
    lam = plan(fig3, fig3_options, n_output=0).lam
    return sample_plan(fig3, lam, TS, tol=fig3_options.tol, options=fig3_options.simulation)


def end_miss(loop, reference, truth) -> float:
    y = output(loop.x[-1], truth.pack())
    return float(np.hypot(*(y[:2] - reference.problem.target[:2])))


@pytest.mark.parametrize("surface", tuple(SURFACES))
def test_identification_recovers_a_table2_surface_from_its_own_simulated_measurements(
    fig3_reference, surface
):
    """Fig. 3's plan driven open loop on ``surface``: within 0.5 s of motion the bank names it (or a curve
    within 5 % of its peak friction) and the mass factor is 1 within 1 %."""
    truth = true_model(fig3_reference.problem.model, Mismatch(surface=surface))
    loop = closed_loop(fig3_reference, open_loop.Controller(fig3_reference), truth, TrackingOptions())
    identifier = Identifier(fig3_reference.problem.model, TS, fig3_reference.options, 4, 1e-12, 1000)
    named_at = None
    for k in range(1, loop.u.shape[0]):
        estimate = identifier.update(Interval(loop.x[k - 1], loop.u[k - 1], loop.x[k]))
        if estimate.surface is not None and named_at is None:
            named_at = k
            first = estimate
    assert named_at is not None and named_at * TS <= 0.5
    peak = SURFACES[surface].peak_friction
    assert first.surface == surface or abs(first.peak_friction - peak) <= 0.05 * peak
    assert first.mass_factor == pytest.approx(1.0, rel=0.01)


def test_the_refinements_bounded_fit_is_the_box_constrained_least_squares_minimum():
    """:func:`bounded_solve` against scipy's bounded least squares on random problems of the refinement's
    size, regularised as the fit is, most with some bounds active, half of them with two nearly
    collinear columns (kappa and gamma where the wheels only creep): within the bounds, and no larger a
    sum of squares."""
    from scipy.optimize import lsq_linear

    rng = np.random.default_rng(7)
    active = 0
    for i in range(400):
        m, y = rng.standard_normal((6, 4)), 3.0 * rng.standard_normal(6)
        if i % 2:
            m[:, 1] = m[:, 0] + 1e-5 * rng.standard_normal(6)
        lo, hi = -rng.uniform(0.0, 1.0, 4), rng.uniform(0.0, 1.0, 4)
        m, y = np.vstack([m, math.sqrt(REGULARISATION) * np.eye(4)]), np.concatenate([y, np.zeros(4)])
        theta = bounded_solve(m.T @ m, m.T @ y, lo, hi)  # as the fit solves it: regularised
        reference = lsq_linear(m, y, bounds=(lo, hi), tol=1e-12).x
        assert np.all((lo <= theta) & (theta <= hi))
        cost = np.sum((m @ theta - y) ** 2)
        assert cost <= np.sum((m @ reference - y) ** 2) + 1e-9 * np.sum(y**2)
        active += bool(np.any((theta == lo) | (theta == hi)))
    assert active > 300


def test_a_ground_grippier_than_the_plans_is_identified_with_its_own_peak_friction():
    """Fig. 6's plan (snow, peak 0.19) driven open loop on dry asphalt (1.17): where the ground shows its
    curve the identified peak is the true one within 5 %, not the plan's (the peak bound's fallback
    to the plan's surface acts only on a peak the intervals have not shown)."""
    problem, options = paper_problem("fig6")
    lam = plan(problem, options, n_output=0).lam
    reference = sample_plan(problem, lam, TS, tol=options.tol, options=options.simulation)
    truth = true_model(problem.model, Mismatch(surface="asphalt_dry"))
    loop = closed_loop(reference, open_loop.Controller(reference), truth, TrackingOptions())
    identifier = Identifier(problem.model, TS, reference.options, 4, 1e-12, 8)
    for k in range(1, loop.u.shape[0]):
        estimate = identifier.update(Interval(loop.x[k - 1], loop.u[k - 1], loop.x[k]))
    assert estimate.peak_friction == pytest.approx(SURFACES["asphalt_dry"].peak_friction, rel=0.05)


def test_on_the_nominal_model_a_replan_from_a_state_on_the_reference_changes_nothing(fig3_reference):
    """From the reference state at t_k the rest of the plan already meets the target: the re-plan keeps it."""
    ref, k = fig3_reference, 30
    problem = replanning.remaining_problem(
        ref.problem.model, ref.x[k], ref.problem.target, ref.problem.basis.order, ref.t[-1] - ref.t[k],
        lambda t: ref.problem.basis.controls(t + ref.t[k], ref.lam),
    )  # fmt: skip
    error, clear = replanning.held_outcome(ref.problem.model, ref.x[k], ref.u[k:], ref.problem.target, TS,
                                           ref.options)  # fmt: skip
    new, record = replanning.replan(problem, (error, clear), PlannerOptions(simulation=ref.options),
                                    3.0, k, k + 2, TS, ref.hold)  # fmt: skip
    assert error < 1e-4
    assert new is None and record.status == "kept" and not record.accepted


def test_a_replans_torque_limit_task_goes_below_the_plans_constraint_tasks_or_tightens_their_own():
    discs = ObstacleTask([[2.5, -0.6, 0.3]], 0.05)
    assert with_torque_limit(None, 0.7).limit == 0.7
    stacked = with_torque_limit(discs, 0.7)
    assert [t.name for t in stacked.tasks] == ["obstacles", "torque_limit"]
    assert stacked.decays == [discs.decay, TorqueLimitTask.decay] and stacked.tasks[1].limit == 0.7
    assert with_torque_limit(stacked, 0.9) is stacked  # its own bound keeps 0.9 already
    tighter = with_torque_limit(stacked, 0.5)
    assert [t.name for t in tighter.tasks] == ["obstacles", "torque_limit"] and tighter.tasks[1].limit == 0.5
    with_energy = TaskStack([discs, EnergyTask((1.0, 1.0))], [1.0, 0.01])  # a plan's: energy is not carried
    carried = with_torque_limit(with_energy, 0.7)
    assert [t.name for t in carried.tasks] == ["obstacles", "torque_limit"]


@pytest.mark.parametrize("delay", [1, 3])
def test_a_replans_new_torques_start_exactly_replan_delay_samples_after_it_was_started(fig3_reference, delay):
    """On snow the first re-plan is accepted; until k + d the torques committed at k are applied, from k + d
    the new plan's; the outcome ends within 2 cm."""
    truth = true_model(fig3_reference.problem.model, Mismatch(surface="snow"))
    controller = learning.Controller(fig3_reference, learning.Settings(replan_delay=delay))
    loop = closed_loop(fig3_reference, controller, truth, TrackingOptions())
    first = controller.replans[0]
    assert first.accepted and first.effective == first.sample + delay
    assert controller.switches[0] == first.sample + delay
    np.testing.assert_array_equal(loop.u[first.sample : first.effective], controller.committed[0])
    assert end_miss(loop, fig3_reference, truth) < 0.02


@pytest.fixture(scope="module")
def case_2a_reference():
    """Table 3 case 2(a)'s plan (5 m in 2 s, torques up to 2.85 N m of the 3 N m limit), sampled."""
    problem, options = paper_problem("table3_2a")
    lam = plan(problem, options, n_output=0).lam
    return sample_plan(problem, lam, TS, tol=options.tol, options=options.simulation)


@pytest.mark.parametrize("mass_factor", [0.9, 1.1])
def test_with_the_mass_10_percent_off_on_its_own_surface_the_learning_controller_ends_within_1_mm(
    case_2a_reference, mass_factor
):
    """The hardest of the paper plans for it: near the torque limit, where a refinement fitted over the
    bank's 4 intervals only traded the mass against the curve's shape and ended 1.2-1.3 mm off.  Over
    ``memory`` (8) intervals, from 0.5 s on the mass is within 1 % and the peak friction within 2 % at
    every sample."""
    truth = true_model(case_2a_reference.problem.model, Mismatch(mass_factor=mass_factor))
    controller = learning.Controller(case_2a_reference)
    loop = closed_loop(case_2a_reference, controller, truth, TrackingOptions())
    assert end_miss(loop, case_2a_reference, truth) < 1e-3
    after = controller.estimates[int(round(0.5 / TS)) :]
    assert max(abs(e.mass_factor / mass_factor - 1) for e in after) < 0.01
    assert max(abs(e.peak_friction / truth.surface.peak_friction - 1) for e in after) < 0.02
    assert np.max(np.abs(loop.u)) <= truth.robot.torque_limit


def test_the_trial_errors_fall_on_a_mass_mismatch(fig3_reference):
    """The plan driven open loop on the robot 20 % heavier misses by 0.54 m; trial 2's plan, re-made on the
    model identified over trial 1, ends within 10 micrometres."""
    truth = true_model(fig3_reference.problem.model, Mismatch(mass_factor=1.2))
    errors, reference = [], fig3_reference
    for _ in range(2):
        loop = closed_loop(reference, open_loop.Controller(reference), truth, TrackingOptions())
        errors.append(end_miss(loop, reference, truth))
        reference = next_reference(reference, loop, 1e-4)
    assert errors[0] == pytest.approx(0.539, abs=0.005)
    assert errors[1] < 1e-5


def test_every_later_trial_believes_the_peak_friction_the_task_was_planned_for(fig3_reference):
    """Fig. 3's plan (dry asphalt, peak 1.17) on the ground with c1 20 % down: trials 2 and 3 are planned
    on models identified over the trial before, with the true peak, while the peak their identification
    falls back to where the intervals do not show it stays the first plan's (trials.py's docstring)."""
    truth = true_model(fig3_reference.problem.model, Mismatch(c1_factor=0.8))
    planned = fig3_reference.problem.model.surface.peak_friction
    reference, true_peak = fig3_reference, truth.surface.peak_friction
    for _ in range(2):
        loop = closed_loop(reference, open_loop.Controller(reference), truth, TrackingOptions())
        reference = next_reference(reference, loop, 1e-4)
        assert reference.problem.model.surface.peak_friction == pytest.approx(true_peak, rel=0.02)
        assert reference.planned_peak == planned
        assert learning.Controller(reference).identifier.believed_peak == planned


def test_the_learning_controller_never_applies_more_than_the_robots_torque_limit(fig3_reference):
    robot = dataclasses.replace(fig3_reference.problem.model.robot, torque_limit=0.8)
    model = dataclasses.replace(fig3_reference.problem.model, robot=robot)
    reference = dataclasses.replace(
        fig3_reference, problem=dataclasses.replace(fig3_reference.problem, model=model)
    )
    truth = true_model(model, Mismatch(surface="snow"))
    controller = learning.Controller(reference, learning.Settings())
    loop = closed_loop(reference, controller, truth, TrackingOptions())
    assert np.max(np.abs(loop.u)) <= 0.8
    assert np.max(np.abs(controller.applied)) <= 0.8


def test_learning_is_the_first_registered_controller():
    assert next(iter(CONTROLLERS)) == "learning"


@pytest.mark.parametrize(
    "setting, key",
    [("controller.window=1", "controller.window"), ("controller.replan_delay=0", "controller.replan_delay"),
     ("controller.pose_gain=2", "controller.pose_gain"), ("controller.memory=1", "controller.memory"),
     ("controller.peak_friction_max=0.1", "controller.peak_friction_max"),
     ("tracking.trials=0", "tracking.trials")],
)  # fmt: skip
def test_a_bad_learning_key_exits_2_with_its_name(setting, key, capsys):
    from slipplan.app.track import main

    with pytest.raises(SystemExit) as exit_:
        main(["plan=fig3", setting])
    assert exit_.value.code == 2
    assert key in capsys.readouterr().err


def test_the_trials_stop_once_one_ends_within_tol(fig3_reference):
    """On the nominal model trial 1 already ends within tol: no second trial is driven; with the mass 20 %
    up the three trials are driven until one ends within tol (the second)."""
    nominal = true_model(fig3_reference.problem.model, Mismatch())
    heavier = true_model(fig3_reference.problem.model, Mismatch(mass_factor=1.2))
    options = TrackingOptions(trials=3)
    on_nominal = trial_loops(fig3_reference, open_loop.Controller, nominal, options, 1e-4)
    on_heavier = trial_loops(fig3_reference, open_loop.Controller, heavier, options, 1e-4)
    assert len(on_nominal) == 1
    assert (
        len(on_heavier) == 2 and end_error(fig3_reference.problem.target, on_heavier[-1][2], heavier) < 1e-4
    )
