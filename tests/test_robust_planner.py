"""planner.method=robust: Levenberg-Marquardt with an acceptance test, and reachability."""

import numpy as np
import pytest

from slipplan.app.compose import compose_run
from slipplan.app.config import ConfigError, to_run_spec
from slipplan.app.workflow import validate_jobs
from slipplan.planning import PlannerOptions, Status, plan
from slipplan.planning.reachability import max_acceleration, reach_in_time
from tests.conftest import PAPER_EXPERIMENTS, paper_problem


def ice_spec(*overrides, method="robust"):
    return to_run_spec(compose_run(["surface=ice", f"planner.method={method}", *overrides]))


def test_robust_converges_on_ice_where_ecsa_fails():
    ecsa = ice_spec("scenario=task_park", "basis=fourier3", method="ecsa")
    robust = ice_spec("scenario=task_park", "basis=fourier3")
    failed = plan(ecsa.problem, ecsa.options, n_output=0)
    res = plan(robust.problem, robust.options, n_output=0)
    assert failed.status in (Status.diverged, Status.singular) and not failed.converged
    assert res.status is Status.converged and res.final_error < 1e-4
    assert np.max(np.abs(res.lam)) < 10 * max(np.max(np.abs(robust.problem.lambda0)), 1.0)


@pytest.mark.parametrize(
    "overrides",
    [
        ("scenario=task_turn", "basis.order=2"),
        ("scenario=fig_park", "scenario.T=6", "scenario.target=[1,0.5,1.5]"),
    ],
)
def test_no_accepted_robust_step_increases_the_primary_error(overrides):
    spec = ice_spec(*overrides)
    res = plan(spec.problem, spec.options, n_output=0)
    accepted = [it.error_norm for it in res.log if it.accepted]
    assert res.converged and len(accepted) >= 2
    assert all(b <= a for a, b in zip(accepted, accepted[1:], strict=False))


def test_robust_with_a_secondary_task_meets_the_primary_and_lowers_the_secondary():
    base = to_run_spec(compose_run(["experiment=table3_1a", "planner.method=robust"]))
    task = to_run_spec(
        compose_run(["experiment=table3_1a_energy", "planner.method=robust", "planner.stop_rule=first"])
    )
    res0 = plan(base.problem, base.options, n_output=101)
    res1 = plan(task.problem, task.options, n_output=101)
    assert res0.converged and res1.converged and res1.final_error < 1e-4
    assert res1.trajectory.integrals["energy_int"] < res0.trajectory.integrals["energy_int"]


def test_a_target_out_of_friction_reach_is_infeasible_with_a_bounded_lambda():
    for method in ("ecsa", "robust"):
        spec = ice_spec("scenario.target=[50,0,0]", method=method)
        res = plan(spec.problem, spec.options, n_output=11)
        assert res.status is Status.infeasible and not res.converged
        assert "50 m away" in res.message and "scenario.T" in res.message
        np.testing.assert_array_equal(res.lam, spec.problem.lambda0)


def test_the_reach_bound_is_the_friction_limited_acceleration():
    spec = ice_spec()
    model = spec.problem.model
    assert max_acceleration(model) == pytest.approx(0.05 * 9.81)  # mu_max g with F_Z = m g / 2
    assert reach_in_time(model, np.zeros(10), 4.0) == pytest.approx(0.5 * 0.05 * 9.81 * 16)


def test_paper_runs_reach_their_targets_so_the_bound_never_stops_them():
    for name in PAPER_EXPERIMENTS:
        problem, _ = paper_problem(name)
        distance = np.hypot(*(problem.target[:2] - problem.x0[:2]))
        assert distance < reach_in_time(problem.model, problem.x0, problem.basis.horizon)


@pytest.mark.parametrize(
    "override, key",
    [
        ("planner.method=lm", "planner.method"),
        ("planner.damping0=0", "planner.damping0"),
        ("planner.damping0=nan", "planner.damping0"),
        ("planner.damping_factor=1", "planner.damping_factor"),
        ("planner.damping_max=0.5", "planner.damping_max"),
        ("planner.damping_max=inf", "planner.damping_max"),
    ],
)
def test_every_robust_key_rejects_out_of_range_values_by_its_dotted_name(override, key):
    with pytest.raises(ConfigError) as err:
        validate_jobs([override], multirun=False)
    assert key in str(err.value)


def test_ecsa_stays_the_default_so_the_paper_presets_do_not_move():
    for name in ("fig3", "table3_2b_slip"):
        spec = to_run_spec(compose_run([f"experiment={name}"]))
        assert spec.options.method == "ecsa"
    assert paper_problem("table3_1b")[1].method == PlannerOptions().method == "ecsa"


def test_in_the_secondary_phase_a_robust_step_keeps_the_primary_error_below_half_the_tolerance():
    spec = to_run_spec(
        compose_run(["experiment=table3_1b_energy", "planner.method=robust", "planner.secondary_max_iter=15"])
    )
    res = plan(spec.problem, spec.options, n_output=0)
    tol = spec.options.tol
    accepted = [it.error_norm for it in res.log if it.accepted]
    first_met = next(i for i, e in enumerate(accepted) if e < tol)
    after = accepted[first_met:]
    assert res.converged and len(after) > 2
    assert all(b <= a or b < 0.5 * tol for a, b in zip(after, after[1:], strict=False))
    assert res.log[-1].secondary_value < res.log[0].secondary_value
