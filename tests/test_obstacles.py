"""The constraint tasks (obstacles, torque limit), alone and in a stack (Eq. 23), on Fig. 3's problem."""

import dataclasses
import functools
import re
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from slipplan.analysis.obstacles import obstacle_outcomes
from slipplan.app.config import ConfigError
from slipplan.app.problem_config import ignored_discs
from slipplan.app.store import summary_frame
from slipplan.app.workflow import validate_jobs
from slipplan.planning import Status, plan
from slipplan.planning.objectives import make_task
from slipplan.planning.obstacles import ObstacleTask, clearances
from slipplan.planning.torque import TorqueLimitTask
from slipplan.simulation.simulate import IntegratorOptions, simulate
from tests.conftest import paper_problem, paper_spec

TIGHT = IntegratorOptions(rtol=1e-11, atol=1e-13)
DISC = [2.5, -0.6, 0.3]  # conf/experiment/obstacle_park.yaml
TORQUE = ("objective=torque_limit", "planner.decay=[0.5,null]", "objective.torque_limit=0.6")
MARGIN = 0.05


@pytest.fixture(scope="module")
def fig3_plan():
    problem, options = paper_problem("fig3")
    return problem, plan(problem, options)


@functools.cache
def park(method: str):
    """obstacle_park's plan by ``method``, planned once per session."""
    spec = paper_spec("obstacle_park", f"planner.method={method}")
    return spec, plan(spec.problem, spec.options)


@pytest.fixture(params=["ecsa", "robust", "optimal"])
def park_plan(request):
    return park(request.param)


def min_clearance_at_every_step(trajectory, discs) -> float:
    """The smallest d(t) over the integrator's accepted steps and the stored samples, computed here."""
    assert trajectory.step_x is not None and len(trajectory.step_x) > 100  # BDF's own steps
    xy = np.concatenate([trajectory.step_x[:, 1:3], trajectory.x[:, :2]])
    return float(clearances(xy, np.asarray(discs, dtype=float)).min())


def _central_differences(value, lam, h):
    fd = np.empty_like(lam)
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = h
        fd[j] = (value(lam + e) - value(lam - e)) / (2 * h)
    return fd


@pytest.mark.parametrize("task", [ObstacleTask([DISC], MARGIN), TorqueLimitTask(0.6)], ids=lambda t: t.name)
def test_each_constraint_tasks_jacobian_matches_central_finite_differences(fig3_plan, task):
    problem, res = fig3_plan  # Fig. 3's plan crosses the disc and peaks at 0.75 N m: both tasks active

    def sim_at(lam):
        return simulate(problem.model, problem.basis, lam, problem.x0, options=TIGHT, samples=task.samples)

    value, row = task.value_and_jacobian(sim_at(res.lam), problem.basis, res.lam)
    assert value > 0
    fd = _central_differences(
        lambda lam: task.value_and_jacobian(sim_at(lam), problem.basis, lam)[0], res.lam, 1e-6
    )
    assert np.linalg.norm(row - fd) <= 1e-5 * np.linalg.norm(fd)


def test_fig3s_own_plan_crosses_the_obstacle_park_disc(fig3_plan):
    _, res = fig3_plan
    assert res.converged and min_clearance_at_every_step(res.trajectory, [DISC]) < 0


def test_on_obstacle_park_each_method_meets_the_target_and_the_margin_at_every_integrator_step(park_plan):
    spec, res = park_plan
    assert res.status is Status.converged and res.final_error < spec.options.tol
    assert min_clearance_at_every_step(res.trajectory, [DISC]) >= MARGIN
    assert [c.met for c in res.checks] == [True]


def test_the_summary_stores_the_plans_min_clearance_and_peak_torque(park_plan):
    spec, res = park_plan
    row = summary_frame(spec, res).iloc[0]
    assert row["min_clearance"] == pytest.approx(
        min_clearance_at_every_step(res.trajectory, [DISC]), abs=1e-12
    )
    t = np.concatenate([res.trajectory.step_x[:, 0], res.trajectory.t])
    assert np.abs(spec.problem.basis.controls(t, res.lam)).max() <= row["peak_torque"] < 3.0


def test_a_plan_that_cannot_keep_the_margin_is_not_converged_and_says_by_how_much_in_one_line():
    spec = paper_spec("obstacle_park", "scenario.obstacles=[[4.6,0,0.33]]", "planner.max_iter=30")  # by y_d
    res = plan(spec.problem, spec.options)
    assert res.status is Status.max_iterations
    stored = re.search(
        r"The stored plan: obstacles: clearance (\S+) m < objective.margin = 0.05 m \(by (\S+) m\)",
        res.message,
    )
    assert (
        stored
        and float(stored[1]) < 0.05
        and float(stored[2]) == pytest.approx(0.05 - float(stored[1]), abs=1e-3)
    )
    assert "\n" not in res.message


def test_the_stack_obstacles_then_energy_spends_less_energy_than_obstacles_alone_at_the_margin():
    runs = {}
    for objective in (["objective=obstacles"], ["objective=stack", "objective.tasks=[obstacles,energy]"]):
        spec = paper_spec("obstacle_park", *objective, "planner.stop_rule=secondary")
        res = plan(spec.problem, spec.options)
        assert res.converged
        runs[objective[0]] = (
            res.trajectory.integrals["energy_int"],
            min_clearance_at_every_step(res.trajectory, [DISC]),
        )
    (e_alone, d_alone), (e_stack, d_stack) = runs["objective=obstacles"], runs["objective=stack"]
    assert d_alone >= MARGIN and d_stack >= MARGIN
    assert e_stack < e_alone


def test_a_one_task_stack_is_that_tasks_eq_47_for_a_minimising_task():
    """stack [energy] with gamma1 = 1 takes the energy task's own step (gamma1 = 0.01, 0P 1J#)."""
    problem, options = paper_problem("table3_1a_energy")
    alone = plan(problem, options, n_output=0)
    stack = dataclasses.replace(problem, task=make_task("stack", tasks=["energy"]))
    stacked = plan(stack, dataclasses.replace(options, decay=(options.decay[0], 1.0)), n_output=0)
    assert alone.iterations == stacked.iterations
    np.testing.assert_allclose(stacked.lam, alone.lam, rtol=1e-6)  # the same step, up to rounding


@pytest.mark.parametrize(
    "overrides, key",
    [
        (["objective=stack", "objective.tasks=[foo]"], "objective.tasks"),
        (["objective=stack"], "objective.tasks"),
        (["objective=obstacles", "objective.margin=-0.1"], "objective.margin"),
        (["scenario.obstacles=[[1,2]]"], "scenario.obstacles[0]"),  # checked whatever the objective
        (["objective=obstacles", "scenario.obstacles=[[1,2,-0.3]]"], "scenario.obstacles[0] r: must be"),
        (["objective=torque_limit", "objective.torque_limit=0"], "objective.torque_limit"),
        (["objective=obstacles"], "planner.decay"),  # the paper preset's gamma1 0 would ignore the disc
        (["objective=stack", "objective.tasks=[energy,torque_limit]"], "planner.decay"),
        (
            ["objective=stack", "objective.tasks=[obstacles,energy]", "objective.decays=[1]"],
            "objective.decays",
        ),
    ],
)
def test_a_bad_constraint_key_is_rejected_by_its_name(overrides, key):
    with pytest.raises(ConfigError) as err:
        validate_jobs(["experiment=fig3", *overrides], multirun=False)
    assert str(err.value).startswith(key)


def test_the_optimum_around_the_disc_costs_more_energy_than_the_optimum_without_it():
    _, res = park("optimal")
    free = paper_spec("fig3", "objective=energy", "planner.method=optimal")
    without = plan(free.problem, free.options)
    assert without.converged and min_clearance_at_every_step(without.trajectory, [DISC]) < 0
    around, direct = res.trajectory.integrals["energy_int"], without.trajectory.integrals["energy_int"]
    assert direct < around < 1.2 * direct  # docs/planner.md: 0.7955 and 0.8873


@pytest.mark.parametrize("method", ["ecsa", "optimal", "robust planner.trust_radius=0.3"])
def test_a_0_6_n_m_torque_limit_on_fig3s_problem_in_order_3_keeps_the_peak_and_meets_the_target(method):
    spec = paper_spec("fig3", *TORQUE, "basis=fourier3", *f"planner.method={method}".split())
    res = plan(spec.problem, spec.options)
    t = np.concatenate([res.trajectory.step_x[:, 0], res.trajectory.t])
    assert res.converged and res.final_error < spec.options.tol
    assert np.abs(spec.problem.basis.controls(t, res.lam)).max() <= 0.6


def test_fig3s_own_order_2_basis_cannot_keep_0_6_n_m_and_the_status_says_by_how_much_in_one_line():
    """Its smallest peak on the target is ~0.625 N m (SLSQP, docs/planner.md); the plan peaks at 0.748.
    Where 200 iterations that do not converge end moves with the BLAS kernels' rounding (the stored
    plan's peak 0.644 N m with OpenBLAS's Haswell kernels, 0.635 with Prescott's, 0.662 with Sandy
    Bridge's): the stored plan still breaks the limit, by less than the plan does."""
    spec = paper_spec("fig3", *TORQUE)
    res = plan(spec.problem, spec.options)
    assert res.status is Status.max_iterations and "\n" not in res.message
    broken = re.search(
        r"torque_limit: \|u\| (\S+) N m > objective.torque_limit = 0.6 N m \(by (\S+) N m\)", res.message
    )
    assert broken and float(broken[1]) > 0.6
    assert "it may be out of this basis's reach: raise basis.order" in res.message
    stored = re.search(r"The stored plan: torque_limit: \|u\| (\S+) N m > objective", res.message)
    problem, options = paper_problem("fig3")
    t = np.linspace(0.0, problem.basis.horizon, 2001)
    planned_peak = np.abs(problem.basis.controls(t, plan(problem, options).lam)).max()
    assert stored and 0.6 < float(stored[1]) < planned_peak
    assert planned_peak == pytest.approx(0.748, abs=5e-4)


def test_a_torque_limit_too_low_to_reach_the_target_is_infeasible_in_one_line():
    spec = paper_spec("fig3", *TORQUE[:-1], "objective.torque_limit=0.1")
    res = plan(spec.problem, spec.options)
    assert res.status is Status.infeasible and "\n" not in res.message
    assert "with |u_i| <= objective.torque_limit = 0.1 N m the robot covers at most" in res.message


def test_the_obstacle_outcomes_count_per_method_the_runs_that_met_the_target_and_the_margin():
    summary = pd.DataFrame(
        {
            "run_id": ["a", "b", "c", "d"],
            "method": ["ecsa", "ecsa", "robust", "robust"],
            "final_error": [5e-5, 5e-5, 2e-5, 1e-3],
            "tol": [1e-4] * 4,
            "min_clearance": [0.06, 0.04, -0.1, 0.2],
            "margin": [0.05] * 4,
            "converged": [True, False, False, False],
            "energy_int": [1.0, 2.0, 3.0, 5.0],
        }
    )
    table = obstacle_outcomes(summary).set_index("method")
    assert table.loc["ecsa", ["runs", "target_met", "margin_met", "both_met", "converged"]].tolist() == [
        2,
        2,
        1,
        1,
        1,
    ]
    assert table.loc["robust", ["runs", "target_met", "margin_met", "both_met", "converged"]].tolist() == [
        2,
        1,
        1,
        0,
        0,
    ]
    assert table.loc["robust", "median_energy"] == 4.0


def test_the_obstacle_figure_draws_fig3s_plan_and_each_methods_path_with_the_disc(fig3_plan, tmp_path):
    from slipplan.app.store import write_run
    from slipplan.figures.obstacles import obstacles_figure

    fig3 = paper_spec("fig3")
    runs = [write_run(fig3, fig3_plan[1], tmp_path / "runs")]
    runs += [write_run(*park(method), tmp_path / "runs") for method in ("ecsa", "optimal")]
    paths = obstacles_figure([str(r) for r in runs], tmp_path / "obstacles")
    assert all(Path(p).stat().st_size > 10_000 for p in paths)


@pytest.mark.e2e
@pytest.mark.parametrize(
    "override, key",
    [
        ("objective=stack objective.tasks=[foo]", "objective.tasks"),
        ("scenario.obstacles=[[1,2]]", "scenario.obstacles[0]"),
    ],
)
def test_a_bad_constraint_key_on_the_command_line_exits_2_naming_it(override, key, tmp_path):
    import subprocess
    import sys

    slipplan = Path(sys.executable).parent / "slipplan"
    res = subprocess.run(
        [str(slipplan), "objective=stack", override, f"output_root={tmp_path}"],
        capture_output=True,
        text=True,
    )
    assert res.returncode == 2 and key in res.stderr and len(res.stderr.strip().splitlines()) == 1


@pytest.mark.slow
def test_every_run_of_the_obstacles_sweep_meets_its_target_and_its_margin():
    """docs/planner.md's sweep table: 18 runs, each method 6 of 6."""
    from slipplan.app.config import spec_of
    from slipplan.app.workflow import sweep_index

    rows = []
    for run in sweep_index("obstacles"):
        spec = spec_of(run["config"])
        res = plan(spec.problem, spec.options)
        rows.append((spec.options.method, res.converged, res.min_clearance >= MARGIN))
    assert len(rows) == 18 and all(converged and kept for _, converged, kept in rows), rows


def test_the_optimum_with_a_disc_off_the_examples_converges_and_keeps_the_margin():
    """Case 1(a) (task_park, order 3) with a disc on its plan's midpoint, given on the command line."""
    spec = paper_spec(
        "table3_1a",
        "scenario.obstacles=[[1.294,-0.364,0.2]]",
        "objective=obstacles",
        "planner.method=optimal",
    )
    res = plan(spec.problem, spec.options)
    assert res.converged and min_clearance_at_every_step(res.trajectory, [[1.294, -0.364, 0.2]]) >= MARGIN
    assert res.trajectory.integrals["energy_int"] == pytest.approx(
        0.1962, abs=1e-4
    )  # 1(a)'s optimum: not binding


def test_a_plan_whose_verified_re_simulation_breaks_a_constraint_is_constraint_unmet_in_one_line():
    """The iterations see the margin met; the check of the verified trajectory asks for 1 m more."""
    from slipplan.planning.constraint import Check

    class StricterOnTheVerifiedPlan(ObstacleTask):
        def check(self, sim, basis, lam):
            found = super().check(sim, basis, lam)
            verified = sim.sensitivities is None and sim.t.size > 2
            return dataclasses.replace(found, bound=found.bound + 1.0) if verified else found

    spec = paper_spec("obstacle_park")
    problem = dataclasses.replace(spec.problem, task=StricterOnTheVerifiedPlan([DISC], MARGIN))
    res = plan(problem, spec.options)
    assert res.status is Status.constraint_unmet and res.final_error < spec.options.tol
    assert "obstacles: clearance" in res.message and "< objective.margin = 1.05 m (by " in res.message
    assert "\n" not in res.message and isinstance(res.checks[0], Check)


def test_the_optimum_on_obstacle_park_has_the_same_bits_at_one_and_two_blas_threads():
    """SLSQP reads the last bits of its matrix products: plan() runs on one BLAS thread, so a shell
    (a thread per core) and a Snakemake job (one thread) store the same plan."""
    from threadpoolctl import threadpool_limits

    spec = paper_spec("obstacle_park", "planner.method=optimal")
    results = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            results.append(plan(spec.problem, spec.options, n_output=0))
    assert results[0].converged and np.array_equal(results[0].lam, results[1].lam)


@pytest.mark.parametrize(
    "overrides, warned",
    [
        (("objective=energy",), True),
        (("objective=stack", "objective.tasks=[energy]"), True),
        ((), False),  # obstacle_park's own objective=obstacles
        (("objective=stack", "objective.tasks=[obstacles,energy]"), False),
    ],
)
def test_discs_that_the_objective_would_ignore_are_warned_of(overrides, warned):
    message = ignored_discs(paper_spec("obstacle_park", *overrides).resolved)
    assert (message is not None) == warned
    assert not warned or message.startswith("scenario.obstacles: objective=") and "1 disc" in message


def test_a_stacks_settings_outside_a_stack_exit_naming_the_key():
    with pytest.raises(ConfigError) as err:
        validate_jobs(["experiment=obstacle_park", "objective.tasks=[obstacles,energy]"], multirun=False)
    assert str(err.value).startswith("objective.tasks: applies to objective=stack only")


def test_a_disc_over_the_target_is_infeasible_at_once_saying_which():
    spec = paper_spec("obstacle_park", "scenario.obstacles=[[5.0,0.0,0.3]]")
    result = plan(spec.problem, spec.options, n_output=0)
    assert result.status is Status.infeasible and result.iterations == 0
    assert "The target (5, 0) lies within the margin of disc 1 (5, 0, r = 0.3)" in result.message
    assert "\n" not in result.message


def test_a_disc_over_the_start_exits_naming_the_start_pose():
    with pytest.raises(ConfigError) as err:
        validate_jobs(["experiment=obstacle_park", "scenario.obstacles=[[0,0,0.3]]"], multirun=False)
    assert str(err.value).startswith("scenario.start_pose: The start (0, 0) lies within the margin of disc 1")
