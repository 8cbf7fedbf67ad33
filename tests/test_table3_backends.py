"""The paper's twelve runs give the same Table 3 rows with the compiled BDF and with LSODA."""

import pytest

from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.planning import plan
from slipplan.simulation.augmented import INTEGRAL_NAMES as INTEGRALS
from tests.conftest import PAPER_EXPERIMENTS


def run_with(name, method):
    spec = to_run_spec(compose_run([f"experiment={name}", f"planner.integrator={method}"]))
    assert spec.options.simulation.integrator == method
    return plan(spec.problem, spec.options, n_output=spec.n_output)


@pytest.mark.parametrize("name", list(PAPER_EXPERIMENTS))
def test_a_paper_run_gives_the_same_table3_row_to_4_significant_digits_with_bdf_and_lsoda(name):
    """Same status and iterations, and the four integrals of the stored trajectory within 5e-5."""
    bdf, lsoda = run_with(name, "BDF"), run_with(name, "LSODA")
    assert (bdf.status, bdf.iterations) == (lsoda.status, lsoda.iterations)
    assert bdf.trajectory.method == "BDF" and lsoda.trajectory.method == "LSODA"
    for key in INTEGRALS:
        a, b = bdf.trajectory.integrals[key], lsoda.trajectory.integrals[key]
        assert abs(a - b) <= 5e-5 * abs(b), (key, a, b)
