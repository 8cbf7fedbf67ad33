"""What a stored outcome means: machine-speed independent, verified, one simulation, honest messages."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st

from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.model.dynamics import output
from slipplan.planning import PlannerOptions, Status, plan
from slipplan.planning.methods import METHODS
from slipplan.simulation.integrators import METHODS as INTEGRATORS
from slipplan.simulation.simulate import IntegratorOptions, simulate
from slipplan.validation import LIMITS, InvalidValue
from tests.conftest import PAPER_EXPERIMENTS, paper_problem, paper_spec

TIGHTER = IntegratorOptions(rtol=1e-10, atol=1e-12)  # 100x the default tolerances


def error_at(problem, lam, options=TIGHTER) -> float:
    sim = simulate(problem.model, problem.basis, lam, problem.x0, sensitivity=False, options=options)
    assert sim.success, sim.message
    return float(np.linalg.norm(output(sim.x_final, problem.model.pack()) - problem.target))


def test_no_default_budget_reads_the_clock():
    assert PlannerOptions().max_run_s is None and IntegratorOptions().max_simulation_s is None
    spec = paper_spec("fig3")
    assert spec.options.max_run_s is None and spec.options.simulation.max_simulation_s is None


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_each_paper_run_meets_its_tolerance_re_simulated_at_a_100x_tighter_tolerance(name):
    spec = paper_spec(name)
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert res.status is Status.converged
    assert error_at(spec.problem, res.lam) < spec.options.tol


@pytest.mark.parametrize("name", ["table3_1a_energy", "table3_1b_energy", "table3_2a_slip", "table3_2b_slip"])
def test_each_optimal_run_converges_and_meets_its_tolerance_re_simulated_100x_tighter(name):
    spec = paper_spec(name, "planner.method=optimal")
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert res.status is Status.converged and res.optimality <= 1.0
    assert error_at(spec.problem, res.lam) < spec.options.tol


def test_the_optimum_of_2a_slip_is_below_the_slsqp_value_of_0_02346():
    """The optimality test is relative to the gradient at the point, not at the warm start."""
    spec = paper_spec("table3_2a_slip", "planner.method=optimal")
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert res.converged and res.trajectory.integrals["slip_int"] <= 0.02346


def test_y_final_error_and_integrals_are_of_the_one_stored_trajectory():
    spec = paper_spec("table3_1b")
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    y_traj = output(res.trajectory.x_final, spec.problem.model.pack())
    np.testing.assert_array_equal(res.y_final, y_traj)
    assert res.final_error == float(np.linalg.norm(y_traj - spec.problem.target))
    assert res.trajectory.running_integrals[-1][0] == res.trajectory.integrals["energy_int"]
    assert np.isfinite(res.iterate_error) and res.iterate_error < spec.options.tol


def test_a_plan_that_only_the_integration_error_lets_converge_is_unverified():
    """rtol 1e-4: the iterations meet tol by their own simulations; the 100x tighter one does not."""
    spec = paper_spec("fig3", "planner.rtol=1e-4")
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert res.status is Status.unverified and res.iterate_error < spec.options.tol <= res.final_error
    assert f"re-simulated: {res.final_error:.3g}" in res.message


def test_an_expired_run_budget_ends_each_method_with_time_limit():
    for method in METHODS:
        spec = paper_spec("table3_1a_energy", f"planner.method={method}", "planner.max_run_s=1e-9")
        res = plan(spec.problem, spec.options, n_output=11)
        assert res.status is Status.time_limit and "planner.max_run_s" in res.message, method


def test_a_failed_run_stores_its_best_iterate_and_the_trajectory_of_that_lambda():
    problem, options = paper_problem("fig3")
    res = plan(problem, dataclasses.replace(options, max_iter=3), n_output=51)
    best = min(res.log, key=lambda it: it.error_norm)
    assert res.status is Status.max_iterations and res.iterate_error == best.error_norm
    again = simulate(problem.model, problem.basis, res.lam, problem.x0, n_output=51, sensitivity=False,
                     options=TIGHTER)  # fmt: skip
    np.testing.assert_array_equal(again.x_final, res.trajectory.x_final)


def test_an_infeasible_target_says_how_far_lambda0_ends_without_a_nan():
    spec = paper_spec("fig3", "surface=ice", "scenario.target=[50,0,0]")
    res = plan(spec.problem, spec.options, n_output=21)
    assert res.status is Status.infeasible and "nan" not in res.message
    assert f"lambda0, which ends {res.final_error:.3g} from the target" in res.message


def test_robust_counts_its_trial_steps_and_simulations_apart():
    spec = paper_spec("fig3", "planner.method=robust", "planner.max_iter=3")
    res = plan(spec.problem, spec.options, n_output=0)
    assert f"({res.iterations} simulated)" in res.message


def test_advice_names_only_keys_the_method_reads():
    ecsa = plan(*paper_problem("fig3", "planner.max_iter=2"), n_output=0)
    robust = plan(*paper_problem("fig3", "planner.method=robust", "planner.max_iter=2"), n_output=0)
    assert ecsa.status is robust.status is Status.max_iterations
    assert "planner.decay" not in robust.message and "planner.trust_radius" not in ecsa.message


def test_a_decay_rate_out_of_range_names_the_list_entry():
    with pytest.raises(InvalidValue, match=r"^planner\.decay\[0\]: "):
        PlannerOptions(decay=(0.0, 0.0))


def test_the_robust_trust_region_lets_it_reach_an_ice_target_that_its_undamped_first_step_lost():
    overrides = ["surface=ice", "planner.method=robust", "scenario=task_park", "scenario.T=8.0",
                 "scenario.start_pose=[1.0,-1.0,1.0471975511965976]",
                 "scenario.target=[-1.0,2.0,3.141592653589793]"]  # fmt: skip
    spec = to_run_spec(compose_run(overrides))
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert res.status is Status.converged
    steps = [it.step_norm for it in res.log if it.accepted and it.step_norm > 0]
    assert max(steps) <= spec.options.trust_radius * max(np.linalg.norm(res.lam), 10.0)


def plan_ends_with_a_status(method, integrator, order, horizon, speed, objective):
    overrides = [f"planner.method={method}", f"planner.integrator={integrator}", f"basis.order={order}",
                 f"scenario.T={horizon}", f"scenario.start_velocity=[{speed},0,0,{speed},{speed}]",
                 f"objective={objective}", "planner.max_iter=3", "planner.secondary_max_iter=2",
                 "planner.optimizer_max_iter=3", "planner.max_steps=3000", "planner.fallback=none",
                 "n_output=11"]  # fmt: skip
    spec = to_run_spec(compose_run(overrides))
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert isinstance(res.status, Status) and res.message
    assert res.converged == (res.status is Status.converged)
    if res.converged:
        assert res.final_error < spec.options.tol
    assert math.isfinite(res.final_error) or res.status in (Status.integrator_failure, Status.time_limit)


PLAN_GRID = dict(
    method=st.sampled_from(sorted(METHODS)),
    order=st.sampled_from([0, 1, 5, 20]),
    horizon=st.sampled_from([0.5, 4.0, 60.0, LIMITS["scenario.T"].hi]),
    speed=st.sampled_from([0.0, 0.5, -2.0]),
    objective=st.sampled_from(["energy", "slip"]),
)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(integrator=st.sampled_from(sorted(set(INTEGRATORS) - {"Radau"})), **PLAN_GRID)
def test_plan_ends_with_a_status_for_every_method_integrator_order_horizon_and_start_speed(
    method, integrator, order, horizon, speed, objective
):
    """The compiled BDF and LSODA; Radau (up to a minute a plan here: it solves the whole
    10(s+1)-state system densely, in Python) is in the long suite, below."""
    plan_ends_with_a_status(method, integrator, order, horizon, speed, objective)


@pytest.mark.slow
@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow], derandomize=True)
@given(integrator=st.just("Radau"), **PLAN_GRID)
def test_plan_with_radau_ends_with_a_status_for_every_method_order_horizon_and_start_speed(
    method, integrator, order, horizon, speed, objective
):
    assume(order <= 5)  # Radau solves the whole 10(s+1)-state system densely
    plan_ends_with_a_status(method, integrator, order, horizon, speed, objective)
