"""Open-loop robustness of the paper's plans and the wheel-load split."""

import dataclasses

import numpy as np
import pandas as pd
import pytest

from slipplan.analysis.robustness import PERTURBATIONS, execute
from slipplan.app.aggregate import robustness_table
from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.app.store import write_run
from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.planning import plan
from slipplan.simulation.simulate import simulate
from slipplan.tracking.truth import true_model
from tests.conftest import paper_problem


@pytest.fixture(scope="module")
def stored_plans(tmp_path_factory):
    root = tmp_path_factory.mktemp("runs")
    dirs = []
    for experiment in ("fig4", "table3_2b_slip"):
        spec = to_run_spec(compose_run([f"experiment={experiment}", "n_output=11"]))
        dirs.append(write_run(spec, plan(spec.problem, spec.options, n_output=11), root))
    return dirs


def test_robustness_has_a_row_for_every_plan_surface_and_perturbation(stored_plans):
    table = robustness_table([str(d) for d in stored_plans])
    assert len(table) == len(stored_plans) * (len(SURFACES) + len(PERTURBATIONS))
    for _, rows in table.groupby("plan_run_id"):
        assert set(rows[rows.perturbation == "none"].executed_surface) == set(SURFACES)
        assert set(rows[rows.perturbation != "none"].perturbation) == set(PERTURBATIONS)
    assert (table.status == "success").all() and table.position_error.notna().all()


def test_a_plan_run_on_its_own_surface_reproduces_its_stored_terminal_error(stored_plans):
    """To integrator accuracy: the stored y(T) is from the augmented simulation, this from the state alone."""
    table = robustness_table([str(d) for d in stored_plans])
    own = table[(table.executed_surface == table.plan_surface) & (table.perturbation == "none")]
    for _, row in own.iterrows():
        summary = pd.read_parquet(
            next(d for d in stored_plans if d.name == row.plan_run_id) / "summary.parquet"
        )
        y, target = np.array(summary["y_final"].iloc[0]), np.array(summary["y_target"].iloc[0])
        assert row.position_error == pytest.approx(np.hypot(*(y[:2] - target[:2])), abs=1e-6)
        assert row.position_error < 1e-4


def test_an_even_load_split_is_the_symmetric_model_and_an_uneven_one_breaks_the_symmetry():
    problem, _ = paper_problem("fig3")
    lam = problem.basis.repeat([0.5, 0, 0, 0, 0])  # equal torques: straight ahead
    even = dataclasses.replace(problem.model, wheel_load_split=0.5)
    assert np.array_equal(even.pack(), SlipModel(surface=problem.model.surface).pack())
    straight = execute(problem, lam, even)
    uneven = true_model(problem.model, PERTURBATIONS["load split 0.45"])
    assert uneven.wheel_load_split == 0.45
    x_even = simulate(even, problem.basis, lam, problem.x0, sensitivity=False).x_final
    x_uneven = simulate(uneven, problem.basis, lam, problem.x0, sensitivity=False).x_final
    assert abs(x_uneven[2] - x_even[2]) > 1e-6 and straight["status"] == "success"
