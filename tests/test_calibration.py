"""The calibration study of Table 3's open values and the running slip integral."""

import itertools

import numpy as np
import pandas as pd
import pytest

from slipplan.analysis.calibration import SETTING, calibration_table, choose_setting, scores
from slipplan.analysis.paper import TABLE3
from slipplan.app.compose import compose_run
from slipplan.app.config import to_run_spec
from slipplan.app.store import write_run
from slipplan.app.workflow import override_value, sweep_overrides, validate_jobs
from slipplan.model.dynamics import slip_forces_and_jacobian
from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.planning import plan
from slipplan.simulation.augmented import INTEGRAL_NAMES
from tests.conftest import random_states


def calibration_settings():
    runs = sweep_overrides("calibration")
    values = {key: sorted({override_value(r, f"model.{key}") for r in runs}) for key in SETTING}
    return values, runs


def test_every_calibration_config_composes_and_validates():
    values, runs = calibration_settings()
    assert len(runs) == 4 * 6 * 3 * 3
    assert validate_jobs(["+sweep=calibration"], multirun=True) == len(runs)
    assert [float(v) for v in values["lateral_attenuation"]] == [0.9, 0.91, 0.92, 0.93, 0.94, 0.95]
    assert {float(v) for v in values["c4"]} == {0.0, 0.02, 0.04}  # Eq. 5's stated range, and off


SETTINGS = list(
    itertools.product(
        [0.9, 0.925, 0.95], [0.0, 0.02, 0.04], ["saturate", "zero"], ["asphalt_dry", "asphalt_wet"]
    )
)


@pytest.mark.parametrize("k_s, c4, tail, surface", SETTINGS)
def test_every_dissipative_calibration_setting_never_does_positive_work(k_s, c4, tail, surface):
    """The calibration's models with the saturate and zero tails (literal is for comparison only)."""
    model = SlipModel(surface=SURFACES[surface], lateral_attenuation=k_s, c4=c4, friction_tail=tail)
    p = model.pack()
    xs = random_states(np.random.default_rng(12), 2_000, model.robot.half_axle)
    for x in xs:
        fs, _, _ = slip_forces_and_jacobian(x, p)
        assert fs @ x[5:] <= 1e-12 * (np.abs(fs) @ np.abs(x[5:]))


def test_the_literal_tail_is_the_one_calibration_setting_that_can_push_along_the_slip():
    model = SlipModel(surface=SURFACES["asphalt_dry"], friction_tail="literal")
    p = model.pack()
    xs = random_states(np.random.default_rng(12), 2_000, model.robot.half_axle)
    assert max(slip_forces_and_jacobian(x, p)[0] @ x[5:] for x in xs) > 0


CASES = ["table3_1a", "table3_1b", "table3_2a", "table3_2b"]  # Table 3's 0S rows


def synthetic_runs(best=(0.95, 0.0, "saturate")):
    """Runs for every setting and case whose slip ratio is closest to 1 at ``best``."""
    rows = []
    for k_s, c4, tail in itertools.product(
        [0.9, 0.925, 0.95], [0.0, 0.02, 0.04], ["saturate", "zero", "literal"]
    ):
        off = 1.0 + abs(k_s - best[0]) + c4 + (0.05 if tail != best[2] else 0.0)
        for case in CASES:
            energy, slip, motion, smooth = TABLE3[case]
            setting = {"lateral_attenuation": k_s, "c4": c4, "friction_tail": tail}
            values = {
                "energy_int": energy,
                "slip_int": slip * off,
                "motion_int": motion,
                "smooth_int": smooth,
            }
            rows.append({"experiment": case, **setting, "status": "converged", "converged": True, **values})
    return pd.DataFrame(rows)


def test_the_calibration_table_has_a_row_for_every_setting_and_case():
    table = calibration_table(synthetic_runs())
    assert len(table) == 27 * 4 and not table.duplicated([*SETTING, "experiment"]).any()
    for key in INTEGRAL_NAMES:
        assert f"{key}_ratio" in table


def test_the_criterion_picks_the_admissible_setting_with_the_smallest_worst_slip_ratio_that_holds():
    runs = synthetic_runs()
    chosen = choose_setting(calibration_table(runs))
    assert (chosen.lateral_attenuation, chosen.c4, chosen.friction_tail) == (0.95, 0.0, "saturate")
    bad = runs.copy()
    best = (bad.lateral_attenuation == 0.95) & (bad.c4 == 0.0) & (bad.friction_tail == "saturate")
    bad.loc[best, "motion_int"] *= 1.05
    chosen = choose_setting(calibration_table(bad))  # 0.95 no longer holds the motion integral within 3 %
    assert (chosen.lateral_attenuation, chosen.c4, chosen.friction_tail) == (0.925, 0.0, "saturate")
    assert scores(calibration_table(bad))["held"].sum() == 26


def test_the_criterion_never_picks_a_tail_that_leaves_a_spinning_wheel_powerless_or_c4_off_the_papers():
    runs = synthetic_runs(best=(0.95, 0.0, "zero"))  # the zero tail fits best ...
    chosen = choose_setting(calibration_table(runs))
    assert chosen.friction_tail == "saturate" and chosen.c4 == 0.0  # ... but is not admissible


def test_the_running_slip_integral_at_T_is_the_summarys_slip_integral(tmp_path):
    spec = to_run_spec(compose_run(["experiment=table3_2a", "n_output=101"]))
    out = write_run(spec, plan(spec.problem, spec.options, n_output=101), tmp_path)
    trajectory = pd.read_parquet(out / "trajectory.parquet")
    summary = pd.read_parquet(out / "summary.parquet").iloc[0]
    assert trajectory["slip_cum"].iloc[-1] == pytest.approx(summary["slip_int"], rel=1e-6)
    assert trajectory["energy_cum"].iloc[-1] == pytest.approx(summary["energy_int"], rel=1e-6)
    assert (np.diff(trajectory["slip_cum"]) >= 0).all() and trajectory["slip_cum"].iloc[0] == 0.0


def test_the_models_default_k_s_is_the_calibration_criterions_choice():
    """The admissible settings (saturate tail, c4 = 0) over the calibration's k_s grid, planned now."""
    import dataclasses

    from tests.conftest import paper_problem

    values, _ = calibration_settings()
    rows = []
    for case in sorted({override_value(r, "experiment") for r in sweep_overrides("calibration")}):
        problem, options = paper_problem(case)
        for k_s in (float(v) for v in values["lateral_attenuation"]):
            setting = {"lateral_attenuation": k_s, "c4": 0.0, "friction_tail": "saturate"}
            model = dataclasses.replace(problem.model, **setting)
            res = plan(dataclasses.replace(problem, model=model), options)
            rows.append({"experiment": case, **setting, "status": res.status.name, "converged": res.converged,
                         **res.trajectory.integrals})  # fmt: skip
    chosen = choose_setting(calibration_table(pd.DataFrame(rows)))
    assert chosen.lateral_attenuation == SlipModel().lateral_attenuation
