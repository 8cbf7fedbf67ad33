"""planner.method=optimal: the optimum of the secondary objective on the target."""

import numpy as np
import pytest

from slipplan.app.compose import compose_run
from slipplan.app.config import ConfigError, to_run_spec
from slipplan.app.workflow import validate_jobs
from slipplan.planning import Status, plan
from slipplan.simulation.simulate import IntegratorOptions, simulate
from tests.conftest import endpoint_map

TIGHT = IntegratorOptions(rtol=1e-11, atol=1e-13)


def spec_of(experiment, method="optimal", *extra):
    return to_run_spec(compose_run([f"experiment={experiment}", f"planner.method={method}", *extra]))


@pytest.fixture(scope="module", params=["table3_1b_energy", "table3_2b_slip"])
def optimum(request):
    spec = spec_of(request.param)
    return spec, plan(spec.problem, spec.options, n_output=101)


def _gradient(problem, lam):
    sim = simulate(problem.model, problem.basis, lam, problem.x0)
    return problem.task.value_and_jacobian(sim, problem.basis, lam)


def test_the_optimum_meets_the_first_order_conditions_checked_independently(optimum):
    """P grad f = P (grad f + 0J^T nu) for the null-space projector P, so |P grad f|_2 <= sqrt(s) gtol."""
    spec, res = optimum
    problem = spec.problem
    assert res.status is Status.converged, res.message
    _, jac = endpoint_map(problem, res.lam)
    _, grad = _gradient(problem, res.lam)
    projector = np.eye(res.lam.size) - np.linalg.pinv(jac) @ jac
    _, grad_warm = _gradient(problem, _warm_lambda(spec))
    gtol = spec.options.optimality_tol * np.max(np.abs(grad_warm))
    assert np.linalg.norm(projector @ grad) <= np.sqrt(res.lam.size) * gtol
    assert np.linalg.norm(projector @ grad) < 1e-2 * np.linalg.norm(grad)  # and the optimum is not trivial


def _warm_lambda(spec):
    warm = spec_of(spec.experiment, "ecsa", "planner.stop_rule=first")
    return plan(warm.problem, warm.options, n_output=0).lam


def test_the_optimum_meets_the_target_on_a_separate_re_simulation(optimum):
    spec, res = optimum
    y, _ = endpoint_map(spec.problem, res.lam, TIGHT)
    assert np.linalg.norm(y - spec.problem.target) < spec.options.tol


def test_the_optimum_is_never_worse_than_the_ecsa_plan_it_started_from(optimum):
    spec, res = optimum
    ecsa = spec_of(spec.experiment, "ecsa", "planner.stop_rule=first")
    start = plan(ecsa.problem, ecsa.options, n_output=101)
    key = "energy_int" if spec.objective == "energy" else "slip_int"
    assert res.trajectory.integrals[key] <= start.trajectory.integrals[key]
    assert "ecsa (stop_rule=first)" in res.warm_start


def test_the_slip_objectives_gradient_matches_finite_differences():
    spec = spec_of("table3_2b_slip")
    problem, lam = spec.problem, spec.problem.lambda0
    _, grad = _gradient(problem, lam)
    fd = np.empty_like(grad)
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = 1e-6
        up = simulate(problem.model, problem.basis, lam + e, problem.x0, options=TIGHT).integrals["slip_int"]
        down = simulate(problem.model, problem.basis, lam - e, problem.x0, options=TIGHT).integrals[
            "slip_int"
        ]
        fd[j] = (up - down) / 2e-6
    assert np.linalg.norm(grad - fd) <= 1e-4 * np.linalg.norm(fd)


def test_case_1a_energy_reaches_the_independent_solvers_optimum():
    """CasADi + IPOPT in the same basis: 1/2 int u^T u ~ 0.197; the paper reports 0.22."""
    spec = spec_of("table3_1a_energy")
    res = plan(spec.problem, spec.options, n_output=101)
    assert res.converged and res.trajectory.integrals["energy_int"] <= 0.200


@pytest.mark.parametrize(
    "overrides, key",
    [
        (["planner.method=optimal"], "planner.method"),  # objective none: nothing to optimize
        (
            ["objective=energy", "planner.method=optimal", "planner.optimality_tol=0"],
            "planner.optimality_tol",
        ),
        (
            ["objective=slip", "planner.method=optimal", "planner.optimizer_max_iter=0"],
            "planner.optimizer_max_iter",
        ),
    ],
)
def test_the_optimal_methods_keys_are_validated_by_name(overrides, key):
    with pytest.raises(ConfigError) as err:
        validate_jobs(overrides, multirun=False)
    assert key in str(err.value)


def test_optimal_composes_in_a_multirun():
    assert (
        validate_jobs(["experiment=table3_2a_slip,table3_2b_slip", "planner.method=optimal"], multirun=True)
        == 2
    )
