"""The ECSA planner (Eqs. 43-47): Jacobian, convergence, task priority, statuses."""

import re

import numpy as np
import pytest

from slipplan.analysis.paper import TABLE3
from slipplan.model.basis import FourierBasis
from slipplan.planning import PlannerOptions, PlanningProblem, Status, plan
from slipplan.planning.objectives import EnergyTask, SlipTask
from slipplan.simulation.simulate import IntegratorOptions
from tests.conftest import PAPER_EXPERIMENTS, endpoint_map, paper_problem

TIGHT = IntegratorOptions(rtol=1e-11, atol=1e-13)


@pytest.mark.parametrize("name", ["fig3", "fig6"])
def test_endpoint_jacobian_matches_finite_differences(name):
    problem, _ = paper_problem(name)
    lam = problem.lambda0
    _, jac = endpoint_map(problem, lam, TIGHT)
    fd = np.empty_like(jac)
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = 1e-5
        fd[:, j] = (
            endpoint_map(problem, lam + e, TIGHT)[0] - endpoint_map(problem, lam - e, TIGHT)[0]
        ) / 2e-5
    assert np.linalg.norm(jac - fd) <= 1e-5 * np.linalg.norm(fd)


def test_iteration_converges_on_fig3():
    problem, opts = paper_problem("fig3")
    res = plan(problem, opts)
    assert res.status is Status.converged and res.final_error < 1e-4
    assert 15 <= res.iterations <= 25  # the error halves per iteration at gamma = 0.5
    errors = [it.error_norm for it in res.log]
    assert all(b < a for a, b in zip(errors, errors[1:], strict=False))
    # the stored trajectory reaches the target too (an independent re-simulation)
    y_traj = np.array(
        [res.trajectory.x_final[0], res.trajectory.x_final[1], res.trajectory.x_final[2] / 0.163]
    )
    assert np.linalg.norm(y_traj - problem.target) < 1e-4


def test_error_decays_at_the_prescribed_rate():
    """Eq. 13: de/dtheta = -gamma e, so the discrete iteration scales |e| by (1 - gamma) near the solution."""
    problem, opts = paper_problem("table3_1b")
    res = plan(problem, opts)
    ratios = [b.error_norm / a.error_norm for a, b in zip(res.log[5:], res.log[6:], strict=False)]
    np.testing.assert_allclose(ratios, 0.5, atol=0.02)


def test_secondary_energy_task_keeps_the_primary_error_and_lowers_the_energy():
    base_problem, opts = paper_problem("table3_1a")
    task_problem, task_opts = paper_problem("table3_1a_energy")
    base = plan(base_problem, opts)
    first = plan(task_problem, task_opts)
    longer = plan(
        task_problem, PlannerOptions(decay=task_opts.decay, stop_rule="secondary", secondary_max_iter=40)
    )
    e_base = base.trajectory.integrals["energy_int"]
    assert first.converged and longer.converged
    assert first.trajectory.integrals["energy_int"] < e_base
    assert longer.trajectory.integrals["energy_int"] < first.trajectory.integrals["energy_int"]
    k_first = next(it.k for it in longer.log if it.error_norm < 1e-4)
    assert all(it.error_norm < 1e-4 for it in longer.log[k_first:])
    assert longer.final_error < 1e-4


def test_energy_task_value_and_jacobian_are_consistent():
    basis = FourierBasis(3, 6.0)
    lam = np.random.default_rng(0).normal(size=basis.n_params)
    value, jac = EnergyTask((1.0, 1.0)).value_and_jacobian(None, basis, lam)
    fd = [
        (
            EnergyTask((1.0, 1.0)).value_and_jacobian(None, basis, lam + e)[0]
            - EnergyTask((1.0, 1.0)).value_and_jacobian(None, basis, lam - e)[0]
        )
        / 2e-6
        for e in 1e-6 * np.eye(basis.n_params)
    ]
    np.testing.assert_allclose(jac, fd, rtol=1e-7)
    assert value == pytest.approx(0.5 * lam @ basis.gram() @ lam)


def test_secondary_slip_task_lowers_the_slip():
    base = plan(*paper_problem("table3_2b"))
    slip = plan(*paper_problem("table3_2b_slip"))
    assert slip.converged and isinstance(paper_problem("table3_2b_slip")[0].task, SlipTask)
    assert slip.trajectory.integrals["slip_int"] < base.trajectory.integrals["slip_int"]


def test_non_convergence_is_a_status_not_an_exception():
    problem, opts = paper_problem("fig3")
    res = plan(problem, PlannerOptions(decay=opts.decay, max_iter=2))
    assert res.status is Status.max_iterations and not res.converged and "max_iter" in res.message
    assert res.iterations == 3


def test_integrator_failure_is_reported():
    problem, _ = paper_problem("fig3")
    res = plan(problem, PlannerOptions(simulation=IntegratorOptions(max_steps=5, fallback=None)))
    assert res.status is Status.integrator_failure and "integrator" in res.message


def test_a_basis_too_small_for_the_task_is_a_singular_mobility_matrix():
    problem, _ = paper_problem("fig3")
    basis = FourierBasis(0, 4.0)  # s = 2 < 3 outputs: 0G = 0J 0J^T has rank 2
    small = PlanningProblem(problem.model, problem.x0, problem.target, basis, np.array([0.5, 0.5]))
    res = plan(small)
    assert res.status is Status.singular


def test_every_status_message_names_only_config_keys_that_exist():
    from dataclasses import fields

    from slipplan.app.config import SECTIONS

    for status in Status:
        for section, key in re.findall(r"\b(\w+)\.(\w+)\b", status.value):
            assert key in {f.name for f in fields(SECTIONS[section])}, (status.name, section, key)
    named = {s.name for s in Status if re.search(r"\b(planner|basis|scenario)\.\w+", s.value)}
    # infeasible's detail says what to change; diverged's advice is the method's (planning.methods.*.ADVICE)
    assert set(Status.__members__) - named == {"converged", "infeasible", "diverged"}


@pytest.mark.parametrize("name", list(PAPER_EXPERIMENTS))
def test_paper_runs_converge_first_rule(name):
    problem, opts = paper_problem(name)
    res = plan(problem, opts)
    assert res.converged and res.final_error < 1e-4


@pytest.mark.parametrize("name", ["table3_1a", "table3_1b", "table3_2a", "table3_2b"])
def test_table3_rows_without_secondary_task_match_the_paper(name):
    """1/2 int u^T u and int v^T v within 3 % of Table 3 (the model and the algorithm are the paper's)."""
    res = plan(*paper_problem(name))
    energy, _, motion, _ = TABLE3[name]
    assert res.trajectory.integrals["energy_int"] == pytest.approx(energy, rel=0.03)
    assert res.trajectory.integrals["motion_int"] == pytest.approx(motion, rel=0.03)


def test_a_secondary_task_with_zero_decay_rate_is_reported_not_silently_dropped(caplog):
    problem, _ = paper_problem("table3_2b_slip")
    with caplog.at_level("WARNING", logger="slipplan.planning"):
        res = plan(problem, PlannerOptions(decay=(0.5, 0.0), max_iter=1))
    assert "ignored" in caplog.text and res.iterations >= 1
