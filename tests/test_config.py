"""Hydra configs: every preset is the paper's run, sweeps expand, bad configs fail by key."""

import numpy as np
import pytest
from hydra.errors import ConfigCompositionException
from omegaconf.errors import ValidationError

from slipplan.app.compose import CONF_DIR, compose_run
from slipplan.app.config import ConfigError, run_id, to_run_spec
from slipplan.app.workflow import sweep_experiments, sweep_overrides
from tests.conftest import PAPER_EXPERIMENTS

L = 0.163  # the Pioneer 2DX's half axle (Sect. 4)
FIG, TASK = (0.0, 0.0, np.pi / 2, 0.0, 1e-6, 1e-6), (0.0, 0.0, np.pi / 4, 0.0, 1e-4, 1e-4)  # pose, w_dot2..3
PARK, TURN = (5.0, 0.0, np.pi / 2), (5.0, 3.0, 0.0)
LAMBDA_FIG, LAMBDA_TASK = (0.5, 0.01, 0.01, 0.001, 0.001), (0.5, 0.01, 0.01, 0.001, 0.001, 0.001, 0.001)
LAMBDA_2B = (1.5, 0.01, 0.01, 0.001, 0.001, 0.001, 0.001)
#: The paper's runs as its text prints them (Sect. 5, Figs. 3-10, Table 3): surface, objective, start,
#: target, T, order, lambda0 per wheel, (gamma0, gamma1), stop rule of the preset.
PAPER = {
    "fig3": ("asphalt_dry", "none", FIG, PARK, 4.0, 2, LAMBDA_FIG, (0.5, 0.0), "first"),
    "fig4": ("asphalt_wet", "none", FIG, PARK, 4.0, 2, LAMBDA_FIG, (0.5, 0.0), "first"),
    "fig5": ("cobblestones_wet", "none", FIG, PARK, 4.0, 2, LAMBDA_FIG, (0.5, 0.0), "first"),
    "fig6": ("snow", "none", FIG, PARK, 4.0, 2, LAMBDA_FIG, (0.5, 0.0), "first"),
    "table3_1a": ("asphalt_dry", "none", TASK, PARK, 6.0, 3, LAMBDA_TASK, (0.5, 0.01), "first"),
    "table3_1a_energy": ("asphalt_dry", "energy", TASK, PARK, 6.0, 3, LAMBDA_TASK, (0.5, 0.01), "secondary"),
    "table3_1b": ("asphalt_dry", "none", TASK, TURN, 5.0, 3, LAMBDA_TASK, (0.5, 0.1), "first"),
    "table3_1b_energy": ("asphalt_dry", "energy", TASK, TURN, 5.0, 3, LAMBDA_TASK, (0.5, 0.1), "secondary"),
    "table3_2a": ("asphalt_wet", "none", TASK, PARK, 2.0, 3, LAMBDA_TASK, (0.5, 2.5), "first"),
    "table3_2a_slip": ("asphalt_wet", "slip", TASK, PARK, 2.0, 3, LAMBDA_TASK, (0.5, 2.5), "first"),
    "table3_2b": ("asphalt_wet", "none", TASK, TURN, 2.0, 3, LAMBDA_2B, (0.5, 2.5), "first"),
    "table3_2b_slip": ("asphalt_wet", "slip", TASK, TURN, 2.0, 3, LAMBDA_2B, (0.5, 2.5), "first"),
}


def test_there_is_one_preset_per_paper_run_and_the_paper_sweep_runs_each_once():
    assert sorted(PAPER) == sorted(sweep_experiments("paper")) == list(PAPER_EXPERIMENTS)


@pytest.mark.parametrize("name", PAPER_EXPERIMENTS)
def test_every_experiment_composes_into_the_run_the_paper_prints(name):
    surface, objective, start, target, horizon, order, lam0, decay, rule = PAPER[name]
    spec = to_run_spec(compose_run([f"experiment={name}"]))
    assert (spec.experiment, spec.surface, spec.objective) == (name, surface, objective)
    x, y, th, xd, yd, thd = start
    np.testing.assert_allclose(spec.problem.x0, [x, y, L * th, 0, 0, xd, yd, thd, 0, 0], rtol=1e-15)
    np.testing.assert_allclose(spec.problem.target, target, rtol=1e-15)
    assert spec.problem.basis.horizon == horizon and spec.problem.basis.order == order
    np.testing.assert_array_equal(spec.problem.lambda0, np.tile(lam0, 2))
    assert spec.options.decay == decay and spec.options.stop_rule == rule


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
    assert groups == {  # surface, robot, objective: registered from SURFACES, ROBOTS and the tasks' DECAY1
        "scenario",
        "basis",
        "planner",
        "experiment",
        "sweep",
        "hydra",
    }
    assert sorted(str(p.relative_to(CONF_DIR / "hydra")) for p in (CONF_DIR / "hydra").rglob("*.yaml")) == [
        "help/slipplan.yaml",  # `slipplan --help`
        "launcher/slurm.yaml",  # the submitit launcher
    ]
    assert not any((CONF_DIR / g).exists() for g in ("surface", "robot", "objective"))  # no second copy


@pytest.mark.parametrize("objective, gamma1", [("none", 0.0), ("energy", 0.01), ("slip", 2.5)])
def test_an_objective_brings_its_papers_decay_rate_unless_one_is_given(objective, gamma1):
    spec = to_run_spec(compose_run([f"objective={objective}"]))
    assert spec.options.decay == (0.5, gamma1)
    spec = to_run_spec(compose_run([f"objective={objective}", "planner.decay=[0.4,0.2]"]))
    assert spec.options.decay == (0.4, 0.2)


@pytest.mark.parametrize(
    "sweep, every",
    [("paper", 1), ("optimum", 1), ("study", 11), pytest.param("study", 1, marks=pytest.mark.slow)],
    ids=["paper", "optimum", "study-every-11th", "study-all"],
)
def test_composing_a_sweep_once_gives_every_run_the_config_of_its_own_compose(sweep, every):
    """compose_runs (one compose per group option) against compose_run (Hydra, run by run).

    Every 11th run of the 504-run study still has every option of every axis (asserted); the whole
    study is in the long suite.
    """
    from slipplan.app.compose import compose_runs
    from slipplan.app.config import run_config

    runs = sweep_overrides(sweep)[::every]
    assert set().union(*map(set, runs)) == set().union(*map(set, sweep_overrides(sweep)))  # every option
    for overrides, cfg in zip(runs, compose_runs(runs), strict=True):
        assert run_config(cfg) == run_config(compose_run(overrides)), overrides


def test_hydra_overrides_of_a_multirun_are_composed_not_taken_for_settings():
    """`slipplan -m hydra/launcher=slurm hydra.sweep.dir=...` (the SLURM path) validates like any multirun;
    here with Hydra's own `hydra/job_logging` group, which needs no launcher plugin installed."""
    from slipplan.app.compose import compose_runs
    from slipplan.app.config import run_config
    from slipplan.app.workflow import validate_jobs

    overrides = [
        "hydra/job_logging=disabled",
        "experiment=table3_2b,table3_2b_slip",
        "hydra.sweep.dir=/tmp/x",
    ]
    assert validate_jobs(overrides, multirun=True) == 2
    one = ["hydra/job_logging=disabled", "hydra.sweep.dir=/tmp/x", "experiment=table3_2b", "n_output=101"]
    assert run_config(compose_runs([one])[0]) == run_config(compose_run(one))
