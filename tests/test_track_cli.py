"""``slipplan-track`` as a user meets it: it finds the paper's runs, keeps every closed loop in a
directory of its own, says what the table stores, and ends every bad command line in one line."""

import json
import shutil
from pathlib import Path

import pandas as pd
import pytest

from slipplan.app.store import write_run
from slipplan.app.track import main as track_main
from slipplan.app.tracking_store import RUNS, find_plan
from slipplan.planning.planner import plan
from tests.conftest import paper_spec


@pytest.fixture(scope="module")
def store(tmp_path_factory) -> Path:
    """A working directory with Fig. 3's paper run in results/runs/, a decoy alternative of it that
    sorts first, and damaged plans beside them."""
    root = tmp_path_factory.mktemp("track_cli")
    spec = paper_spec("fig3")
    run_dir = write_run(spec, plan(spec.problem, spec.options, n_output=spec.n_output), root / RUNS)
    shutil.copytree(run_dir, root / RUNS / "fig3-asphalt_dry-none-p2-0000000000")  # sorts first
    (root / "results" / "summary.parquet").write_bytes((run_dir / "summary.parquet").read_bytes())
    (root / "a_file").write_text("not a directory")
    (root / "empty_dir").mkdir()
    for name in ("bad_yaml", "truncated", "no_trajectory"):
        shutil.copytree(run_dir, root / name)
    (root / "bad_yaml" / "config.yaml").write_text(": : :\n")
    summary = root / "truncated" / "summary.parquet"
    summary.write_bytes(summary.read_bytes()[:300])
    (root / "no_trajectory" / "trajectory.parquet").unlink()
    return root


@pytest.fixture
def in_store(store, monkeypatch) -> Path:
    monkeypatch.chdir(store)
    return store


FAST = "tracking.hold=mean"  # the reference without the corrected hold's Gauss-Newton steps: quicker


def track(argv: list[str], capsys) -> tuple[str, Path]:
    """Run ``slipplan-track argv``; (its last line, the directory that line names)."""
    track_main(argv)
    last = capsys.readouterr().out.strip().splitlines()[-1]
    return last, Path(last.rsplit(" -> ", 1)[1]).parent


def test_an_experiment_name_finds_the_run_of_its_own_config_not_the_first_alphabetically(in_store):
    expected = RUNS / paper_spec("fig3").run_id
    assert sorted(p.name for p in RUNS.iterdir())[0] != expected.name  # the decoy sorts first
    assert find_plan("fig3") == expected
    assert find_plan(str(expected)) == expected  # a path still works


def test_an_experiment_whose_paper_run_is_not_stored_says_how_to_make_it(in_store, capsys):
    with pytest.raises(SystemExit) as exit_:
        track_main(["plan=fig4", "controller=open_loop"])
    err = capsys.readouterr().err
    assert exit_.value.code == 2 and err.count("\n") == 1
    assert err.startswith("slipplan-track: invalid config: plan: fig4's paper run results/runs/fig4-")
    assert "snakemake --cores 2" in err and "slipplan experiment=fig4 output_root=results/runs" in err


def test_open_loop_runs_on_fig3s_stored_paper_run(in_store, capsys):
    last, out = track(["plan=fig3", "controller=open_loop"], capsys)
    table = pd.read_parquet(out / "tracking.parquet")
    assert list(table["controller"]) == ["open_loop"] and table["status"][0] == "completed"
    assert table["plan_run_id"][0] == paper_spec("fig3").run_id
    assert last.startswith("slipplan-track: open_loop on none (no noise): completed")


def test_two_controllers_leave_two_results_each_in_a_directory_named_by_its_config(in_store, capsys):
    plan_id = paper_spec("fig3").run_id
    outs = {c: track(["plan=fig3", f"controller={c}", FAST], capsys)[1] for c in ("tvlqr", "backstepping")}
    for controller, out in outs.items():
        assert out.parent == Path("results/tracking/single")
        assert out.name.startswith(f"{plan_id}-{controller}-")
        assert list(pd.read_parquet(out / "tracking.parquet")["controller"]) == [controller]
    _, other = track(["plan=fig3", "controller=tvlqr", FAST, "truth.mass_factor=1.1"], capsys)
    assert other not in outs.values() and (outs["tvlqr"] / "tracking.parquet").is_file()


@pytest.mark.parametrize("controller", ["nmpc", "learning"])
def test_a_tracking_torque_limit_below_the_plans_peak_is_kept_not_clipped(controller, in_store, capsys):
    """Fig. 3's plan peaks at 0.75 N m: under tracking.torque_limit=0.7 the controllers that plan keep
    0.7 in their own steps and re-plans, so the loop's clip never acts."""
    rows = {}
    for name in (controller, "open_loop"):
        _, out = track(["plan=fig3", f"controller={name}", FAST, "tracking.torque_limit=0.7"], capsys)
        rows[name] = pd.read_parquet(out / "tracking.parquet").iloc[0]
    row, open_loop = rows[controller], rows["open_loop"]
    assert open_loop["saturated_share"] > 0  # the plan itself passes the limit
    assert row["torque_limit"] == 0.7 and row["peak_torque"] <= 0.7
    assert row["saturated_share"] == 0 and row["position_error"] < 0.01


def test_a_replan_past_the_tracking_torque_limit_is_planned_again_within_it(in_store, capsys):
    """Fig. 3's plan (peak 0.75 N m) under tracking.torque_limit=0.76 with the mass 20 % up: the
    learned model's re-plans need 0.82-0.89 N m, and planned again with the limit as a task they
    keep it (without that every one was rejected and the robot ended 0.54 m off)."""
    argv = ["plan=fig3", "controller=learning", "tracking.torque_limit=0.76", "truth.mass_factor=1.2"]
    row = pd.read_parquet(track(argv, capsys)[1] / "tracking.parquet").iloc[0]
    replans = json.loads(row["replan_log"])
    assert replans and all(r["accepted"] and r["peak_torque"] <= 0.76 for r in replans)
    assert row["saturated_share"] == 0 and row["position_error"] < 1e-3


def test_with_trials_the_table_holds_a_row_per_trial_driven_and_the_line_names_the_last(in_store, capsys):
    last, out = track(["plan=fig3", "truth.mass_factor=1.2", "tracking.trials=3", FAST], capsys)
    table = pd.read_parquet(out / "tracking.parquet")
    trials = list(table["trial"])
    assert trials == list(range(1, len(trials) + 1)) and len(trials) >= 2
    assert set(table["controller"]) == {"learning"}
    assert f"(no noise, trial {trials[-1]}): " in last
    assert pd.read_parquet(out / "trajectories.parquet")["run_id"].nunique() == len(trials)


def test_rerunning_the_same_config_rewrites_its_own_directory_with_the_same_figures(in_store, capsys):
    argv = ["plan=fig3", "controller=open_loop", FAST, "truth.c1_factor=0.9"]
    _, first = track(argv, capsys)
    before = pd.read_parquet(first / "tracking.parquet")
    _, second = track(argv, capsys)
    after = pd.read_parquet(second / "tracking.parquet")
    assert first == second and len(after) == 1
    assert after["position_error"][0] == before["position_error"][0]


def test_the_console_and_the_table_agree_on_the_seed_minus_one_is_no_noise(in_store, capsys):
    last, out = track(["plan=fig3", "controller=open_loop", FAST, "tracking.seed=5"], capsys)
    assert "(no noise)" in last and "seed" not in last
    assert pd.read_parquet(out / "tracking.parquet")["seed"][0] == -1
    noisy = ["plan=fig3", "controller=open_loop", FAST, "tracking.seed=5", "tracking.position_noise=0.01"]
    last, out = track(noisy, capsys)
    assert "(seed 5)" in last and pd.read_parquet(out / "tracking.parquet")["seed"][0] == 5


def test_help_is_plain_user_facing_text_with_examples_and_where_results_go(capsys):
    with pytest.raises(SystemExit) as exit_:
        track_main(["--help"])
    text = capsys.readouterr().out
    assert exit_.value.code == 0
    assert "``" not in text and ":mod:" not in text and ":func:" not in text
    assert "slipplan-track plan=fig3 controller=tvlqr" in text and "results/tracking/single/" in text


#: (command line, exit code): odd command lines, each ending in one line on stderr (the fuzz list).
ODD = [
    ("plan=results", 2),  # a summary.parquet but no config.yaml
    ("plan=fig3 output_root=a_file/x", 1),  # cannot be created
    ("--matrix --out a_file/o fig3", 1),
    ("plan=fig3 tracking.sample_period=0", 2),
    ("plan=fig3 tracking.sample_period=0.07", 2),  # does not divide T
    ("plan=fig3 tracking.sample_period=nan", 2),
    ("plan=fig3 tracking.sample_period=inf", 2),
    ("plan=fig3 tracking.sample_period=-0.05", 2),
    ("plan=fig3 tracking.sample_period=abc", 2),
    ("plan=fig3 tracking.sample_period=[0.05]", 2),
    ("plan=fig3 tracking.seed=1.5", 2),
    ("plan=fig3 tracking.seed=-1", 2),
    ("plan=fig3 tracking.hold=right", 2),
    ("plan=fig3 tracking.delay_samples=2", 2),
    ("plan=fig3 tracking.torque_limit=inf", 2),
    ("plan=fig3 tracking.heading_noise=nan", 2),
    ("plan=fig3 tracking.pose_filter=0", 2),
    ("plan=fig3 tracking.pose_filter=null", 2),
    ("plan=fig3 tracking.dead_reckoning_sigma=0", 2),
    ("plan=fig3 tracking.dead_reckoning_sigma=abc", 2),
    ("plan=fig3 tracking.slip_guard=0", 2),
    ("plan=fig3 tracking.slip_guard=2.5", 2),
    ("plan=fig3 tracking.slip_guard=abc", 2),
    ("plan=fig3 tracking.slip_guard=nan", 2),
    ("plan=fig3 tracking.foo=1", 2),
    ("plan=fig3 tracking=5", 2),
    ("plan=fig3 truth.surface=gravel", 2),
    ("plan=fig3 truth.mass_factor=-1", 2),
    ("plan=fig3 truth.c1_factor=abc", 2),
    ("plan=fig3 truth.wheel_load_split=2", 2),
    ("plan=fig3 truth.bar=1", 2),
    ("plan=fig3 truth=[1,2]", 2),
    ("plan=fig3 controller=", 2),
    ("plan=fig3 controller=lqr", 2),
    ("plan=fig3 controller=null", 2),
    ("plan=fig3 controller.foo=1", 2),
    ("plan=fig3 controller=tvlqr controller.r=-1", 2),
    ("plan=fig3 controller.iterations=1.5", 2),
    ("plan=fig3 controller.name=foo", 2),
    ("plan=", 2),
    ("plan=null", 2),
    ("plan=nonexistent", 2),
    ("plan=fig33", 2),
    ("plan=a_file", 2),
    ("plan=empty_dir", 2),
    ("plan=bad_yaml", 2),
    ("plan=truncated", 2),
    ("plan=no_trajectory", 2),
    ("plan=[1,2]", 2),
    ("plan=fig3 output_root=", 2),
    ("plan=fig3 output_root=null", 2),
    ("plan=fig3 output_root=[a]", 2),
    ("plan=fig3 plannable_cache=", 2),
    ("plan=fig3 plannable_cache=[a]", 2),
    ("plan=fig3 plannable_cache=a_file/x", 1),  # cannot be created
    ("plan=fig3 foo=1", 2),
    ("plan=fig3 +foo=1", 2),
    ("plan=fig3 ~plan", 2),
    ("plan=fig3 ~controller", 2),
    ("plan=fig3 matrix.seeds=5", 2),
    ("plan=fig3 matrix.controllers=[]", 2),
    ("plan=fig3 matrix.surfaces=snow", 2),
    ("plan=fig3 matrix.bogus=1", 2),
    ("plan=fig3 matrix=5", 2),
    ("plan=fig3 =1", 2),
    ("plan=fig3 tracking.sample_period", 2),
    ("plan=${oc.env:SLIPPLAN_NO_SUCH_VARIABLE}", 2),
    ("--cfg tracking.foo=1", 2),
    ("--cfg controller=lqr", 2),
    ("--matrix", 2),
    ("--matrix --out o", 2),
    ("--matrix --out o --chunk -1 fig3", 2),
    ("--matrix --out o --chunks 0 fig3", 2),
    ("--matrix --out o --chunk abc fig3", 2),
    ("--matrix --out o --chunks 1000 --chunk 998 fig3", 2),  # a chunk with no (plan, cell) pair
    ("--matrix --out o results", 2),
    ("--matrix --out o --set matrix.seeds=5 fig3", 2),
    ("--bogus", 2),
    ("plan=fig3 --chunk -1", 2),
    ("plan=fig3 --set tracking.seed=1", 2),
]


@pytest.mark.parametrize("line, code", ODD, ids=[line for line, _ in ODD])
def test_an_odd_command_line_ends_in_one_line_and_exit_2_for_config_or_1_for_io(line, code, in_store, capsys):
    with pytest.raises(SystemExit) as exit_:
        track_main(line.split(" "))
    err = capsys.readouterr().err
    assert exit_.value.code == code, err
    assert err.startswith("slipplan-track: ") and err.count("\n") == 1 and "Traceback" not in err
    if code == 1:
        assert err.startswith(
            ("slipplan-track: output_root: ", "slipplan-track: --out: ", "slipplan-track: plannable_cache: ")
        )


def test_one_closed_loop_prints_one_line_even_where_it_re_plans(store, tmp_path):
    """The learning controller re-plans under the mass 20 % up: the planner's iterations and the
    plannability run stay off the console (a subprocess: the console is the command's own)."""
    import subprocess
    import sys

    cmd = [str(Path(sys.executable).parent / "slipplan-track"), "plan=fig3", "truth.mass_factor=1.2",
           FAST, f"output_root={tmp_path}"]  # fmt: skip
    res = subprocess.run(cmd, cwd=store, capture_output=True, text=True)
    assert res.returncode == 0 and res.stderr == "", res.stderr
    (line,) = res.stdout.splitlines()
    assert line.startswith("slipplan-track: learning on mass x1.2 (no noise): completed")
    (table,) = tmp_path.glob("*/tracking.parquet")
    assert pd.read_parquet(table)["replans"].iloc[0] > 0


@pytest.mark.e2e
def test_slipplan_track_gives_the_same_bits_at_one_and_two_blas_threads(store, tmp_path):
    """The corrected hold's first interval falls back to Radau, whose LU runs on one BLAS thread."""
    import os
    import subprocess
    import sys

    rows = []
    for threads in ("1", "2"):
        out = tmp_path / threads
        env = {**os.environ, "OPENBLAS_NUM_THREADS": threads}
        cmd = [str(Path(sys.executable).parent / "slipplan-track"), "plan=fig3", "controller=tvlqr",
               "truth.mass_factor=1.1", f"output_root={out}"]  # fmt: skip
        res = subprocess.run(cmd, cwd=store, env=env, capture_output=True, text=True)
        assert res.returncode == 0, res.stderr
        (table,) = out.glob("*/tracking.parquet")
        rows.append(pd.read_parquet(table).drop(columns=[c for c in pd.read_parquet(table) if "wall" in c]))
    pd.testing.assert_frame_equal(rows[0], rows[1], check_exact=True)
    assert rows[0]["reference_error"].iloc[0] > 0
