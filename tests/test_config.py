"""Hydra configs: every preset is the paper's run, sweeps expand, bad configs fail by key."""

from pathlib import Path

import numpy as np
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

from slipplan.analysis.paper import PAPER_RUNS
from slipplan.app.config import ConfigError, run_id, to_run_spec
from slipplan.app.workflow import CONF_DIR, compose_run, override_value, sweep_overrides

EXPERIMENTS = sorted(p.stem for p in (CONF_DIR / "experiment").glob("*.yaml"))


def test_there_is_one_preset_per_paper_run():
    assert EXPERIMENTS == sorted(PAPER_RUNS)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_every_experiment_composes_into_the_papers_run(name):
    spec = to_run_spec(compose_run([f"experiment={name}"]))
    run = PAPER_RUNS[name]
    assert spec.experiment == name and spec.surface == run.surface and spec.objective == run.objective
    np.testing.assert_allclose(spec.problem.x0, run.x0, rtol=1e-15)
    np.testing.assert_allclose(spec.problem.target, run.target, rtol=1e-15)
    assert spec.problem.basis.horizon == run.horizon and spec.problem.basis.order == run.order
    np.testing.assert_array_equal(spec.problem.lambda0, np.tile(run.lambda0_per_wheel, 2))
    assert spec.options.decay == run.decay
    expected_rule = "secondary" if run.objective == "energy" else "first"
    assert spec.options.stop_rule == expected_rule


def test_paper_sweep_is_exactly_the_twelve_runs():
    runs = sweep_overrides("paper")
    assert sorted(override_value(r, "experiment") for r in runs) == sorted(PAPER_RUNS)


def test_study_sweep_is_the_full_grid_and_its_runs_convert():
    runs = sweep_overrides("study")
    assert len(runs) == 7 * 2 * 3 * 3 * 2 * 2  # surfaces, scenarios, objectives, orders, decays, methods
    for overrides in (runs[0], runs[len(runs) // 2], runs[-1]):
        spec = to_run_spec(compose_run(overrides))
        assert spec.experiment == "" and spec.run_id.startswith("run-")


def test_run_id_is_readable_and_stable():
    a = run_id(compose_run(["experiment=fig4"]))
    assert a == run_id(compose_run(["experiment=fig4"]))
    assert a.startswith("fig4-asphalt_wet-none-p2-")
    assert a != run_id(compose_run(["experiment=fig4", "planner.tol=1e-5"]))
    assert a == run_id(compose_run(["experiment=fig4", "output_root=/elsewhere"]))


def test_a_run_outside_the_presets_has_an_empty_experiment():
    spec = to_run_spec(compose_run(["surface=ice", "objective=energy", "basis.order=4"]))
    assert spec.experiment == "" and spec.problem.basis.n_params == 18
    assert spec.problem.lambda0[:9].tolist() == [0.5, 0.01, 0.01] + [0.001] * 6


@pytest.mark.parametrize(
    "override, key",
    [
        ("scenario.T=-1", "scenario.T"),
        ("basis.order=-1", "basis.order"),
        ("planner.tol=0", "planner.tol"),
        ("planner.decay=[0.5]", "planner.decay"),
        ("basis.lambda0=[1,2]", "basis.lambda0"),
    ],
)
def test_invalid_values_name_their_key(override, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        to_run_spec(compose_run([override]))


@pytest.mark.parametrize(
    "override, words",
    [
        ("surface=gravel", ["surface/gravel", "asphalt_dry", "ice"]),
        ("planner.tolx=1", ["planner.tolx"]),
        ("planner.tol=abc", ["planner.tol"]),
        ("planner.stop_rule=last", ["planner.stop_rule", "first, secondary"]),
        ("basis.order=two", ["basis.order"]),
    ],
)
def test_hydra_rejects_unknown_names_keys_and_types_by_their_full_key(override, words):
    with pytest.raises((ConfigCompositionException, ValidationError)) as err:
        compose_run([override])
    text = str(err.value) + str(err.value.__cause__)
    for word in words:
        assert word in text


def test_every_config_file_is_in_a_known_group():
    groups = {p.name for p in CONF_DIR.iterdir() if p.is_dir()}
    assert groups == {
        "robot",
        "surface",
        "scenario",
        "objective",
        "basis",
        "planner",
        "experiment",
        "sweep",
        "hydra",
    }
    assert sorted(p.name for p in (CONF_DIR / "hydra").rglob("*.yaml")) == ["slurm.yaml"]  # the launcher
    assert len(list(Path(CONF_DIR, "surface").glob("*.yaml"))) == 7


@pytest.mark.parametrize("objective, gamma1", [("none", 0.0), ("energy", 0.01), ("slip", 2.5)])
def test_an_objective_brings_its_papers_decay_rate_unless_one_is_given(objective, gamma1):
    spec = to_run_spec(compose_run([f"objective={objective}"]))
    assert spec.options.decay == (0.5, gamma1)
    spec = to_run_spec(compose_run([f"objective={objective}", "planner.decay=[0.4,0.2]"]))
    assert spec.options.decay == (0.4, 0.2)
