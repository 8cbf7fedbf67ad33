"""The command lines fail in one line that names the cause, before any work, and write nothing complete."""

import errno
import subprocess
import sys
from pathlib import Path

import pyarrow.parquet as pq
import pytest

from slipplan.app import cli
from slipplan.app.workflow import sweep_index

BIN = Path(sys.executable).parent


def slipplan(*args, tool="slipplan"):
    return subprocess.run([str(BIN / tool), *args], capture_output=True, text=True)


@pytest.mark.e2e
@pytest.mark.parametrize("override", ["surface=null", "=3", "surface=gravel", "planner.decay=[0,0]"])
def test_a_bad_command_line_ends_in_one_config_error_line_and_exit_2(override, tmp_path):
    res = slipplan(override, f"output_root={tmp_path}")
    assert res.returncode == 2, res.stderr
    lines = res.stderr.strip().splitlines()
    assert (
        len(lines) == 1
        and lines[0].startswith("slipplan: invalid config: ")
        and "Traceback" not in res.stderr
    )
    assert not any(tmp_path.iterdir())


@pytest.mark.e2e
def test_a_multirun_validates_every_job_before_the_first_starts(tmp_path):
    res = slipplan("-m", "surface=snow,ice", "basis.order=2,30", f"output_root={tmp_path}")
    assert res.returncode == 2 and "basis.order" in res.stderr
    assert not any(tmp_path.iterdir())  # the three valid jobs did not run either


@pytest.mark.e2e
def test_an_unwritable_output_root_ends_before_planning_in_one_line_naming_it(tmp_path):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a directory")
    res = slipplan("experiment=fig3", f"output_root={blocker}/runs")
    assert res.returncode == 1 and res.stderr.strip().splitlines() == [
        f"slipplan: cannot write to the output root {blocker}/runs: Not a directory"
    ]
    assert "k=" not in res.stdout  # nothing was planned


def test_a_full_disk_ends_in_one_line_naming_the_run_and_leaves_no_summary(tmp_path, monkeypatch, capsys):
    """ENOSPC while the trajectory is written: the run directory has no summary, so it is incomplete."""
    from slipplan.app import store
    from tests.conftest import paper_spec

    def full(*args, **kwargs):
        raise OSError(errno.ENOSPC, "No space left on device")

    monkeypatch.setattr(store.pq, "write_table", full)
    spec = paper_spec("fig3", "planner.max_iter=1", "n_output=11")
    with pytest.raises(SystemExit) as stop:
        cli.execute(spec, tmp_path)
    assert stop.value.code == 1
    (line,) = capsys.readouterr().err.strip().splitlines()
    assert (
        line
        == f"slipplan: could not store run {spec.run_id} in {tmp_path / spec.run_id}: No space left on device"
    )
    assert not (tmp_path / spec.run_id / "summary.parquet").exists()


@pytest.mark.e2e
def test_slipplan_batch_skips_a_stored_sound_run_and_redoes_a_damaged_one(tmp_path):
    args = ["--sweep", "ci", "--indices", "0", "--output-root", str(tmp_path)]
    first = slipplan(*args, tool="slipplan-batch")
    assert first.returncode == 0, first.stderr
    (run_dir,) = tmp_path.iterdir()
    again = slipplan(*args, tool="slipplan-batch")
    assert "stored and sound, skipped" in again.stderr
    (run_dir / "iterations.parquet").unlink()
    redo = slipplan(*args, tool="slipplan-batch")
    assert "skipped" not in redo.stderr and pq.read_metadata(run_dir / "iterations.parquet").num_rows > 0


@pytest.mark.e2e
def test_slipplan_batch_refuses_runs_whose_configs_changed_since_the_workflow_listed_them(tmp_path):
    run_id = sweep_index("ci")[0]["run_id"]
    args = ["--sweep", "ci", "--indices", "0", "--expect", run_id + "x", "--output-root", str(tmp_path)]
    res = slipplan(*args, tool="slipplan-batch")
    assert res.returncode == 1 and "no longer resolve to" in res.stderr and not any(tmp_path.iterdir())


@pytest.mark.e2e
def test_a_multirun_ends_with_one_summary_of_its_runs_in_its_own_root(tmp_path):
    res = slipplan(
        "-m", "experiment=fig3,fig4", "planner.max_iter=1", "n_output=11", f"output_root={tmp_path}"
    )
    assert res.returncode == 0, res.stderr
    summary = pq.read_table(tmp_path / "summary.parquet").to_pandas()
    assert sorted(summary["experiment"]) == ["fig3", "fig4"]
    assert f"their summary: {tmp_path / 'summary.parquet'}" in res.stderr


def test_runs_outside_the_workflow_never_write_where_its_runs_live():
    assert cli.with_multirun_root(["experiment=fig3"]) == ["experiment=fig3"]  # single: results/single
    mine = cli.with_multirun_root(["-m", "surface=snow,ice", "basis.order=2,3"])
    assert mine[-1].startswith("output_root=results/multirun/basis.order_2_3_surface_snow_ice-")
    assert cli.with_multirun_root(["-m", "surface=snow,ice", "output_root=x"])[-1] == "output_root=x"
    from slipplan.app.config import SlipplanConf

    assert SlipplanConf().output_root == "results/single"
