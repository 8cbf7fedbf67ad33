"""The slipplan command end to end: Parquet files, columns, dtypes, provenance, determinism."""

import platform
import subprocess
import sys
from pathlib import Path

import pandas as pd
import pyarrow.parquet as pq
import pytest

from slipplan.app.integrity import read_provenance
from slipplan.app.store import ITERATION_COLUMNS, TRAJECTORY_COLUMNS

BIN = Path(sys.executable).parent
pytestmark = pytest.mark.e2e  # the slipplan command in a subprocess
QUICK = ["experiment=table3_2b", "n_output=101"]
SUMMARY_COLUMNS = (
    "run_id experiment surface scenario objective stop_rule fourier_order decay0 decay1 T x0 y_target "
    "lambda0 lambda y_final status message converged iterations final_error energy_int slip_int "
    "motion_int smooth_int wall_s"
).split()
TIMINGS = {"wall_s", "max_simulation_s"}  # the only columns that may differ between runs


def slipplan(*args, cwd=None):
    return subprocess.run([str(BIN / "slipplan"), *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture(scope="module")
def two_runs(tmp_path_factory):
    dirs = []
    for k in range(2):
        root = tmp_path_factory.mktemp(f"runs{k}")
        res = slipplan(*QUICK, f"output_root={root}")
        assert res.returncode == 0, res.stderr
        (run_dir,) = root.iterdir()
        dirs.append(run_dir)
    return dirs


def test_a_run_writes_its_four_files_under_its_run_id(two_runs):
    run_dir = two_runs[0]
    assert run_dir.name.startswith("table3_2b-asphalt_wet-none-p3-")
    assert sorted(p.name for p in run_dir.iterdir()) == sorted(
        ["config.yaml", "iterations.parquet", "summary.parquet", "trajectory.parquet"]
    )


def test_parquet_files_have_the_documented_columns_and_dtypes(two_runs):
    run_dir = two_runs[0]
    tr = pd.read_parquet(run_dir / "trajectory.parquet")
    assert list(tr.columns) == TRAJECTORY_COLUMNS
    assert isinstance(tr["mode1"].dtype, pd.CategoricalDtype)
    assert list(tr["mode1"].cat.categories) == ["braking", "driving"]
    assert len(tr) >= 101 and tr["t"].is_monotonic_increasing
    assert tr["t"].iloc[0] == 0 and tr["t"].iloc[-1] == pytest.approx(2.0)
    it = pd.read_parquet(run_dir / "iterations.parquet")
    assert list(it.columns) == ITERATION_COLUMNS and it["k"].dtype == "int64"
    summary = pd.read_parquet(run_dir / "summary.parquet")
    assert set(SUMMARY_COLUMNS) <= set(summary.columns) and len(summary) == 1
    row = summary.iloc[0]
    assert row["converged"] and row["status"] == "converged" and row["final_error"] < 1e-4
    assert len(row["lambda"]) == 14 and len(row["x0"]) == 10 and row["experiment"] == "table3_2b"


def test_every_file_carries_its_provenance(two_runs):
    for name in ("trajectory", "iterations", "summary"):
        meta = read_provenance(two_runs[0] / f"{name}.parquet")
        assert meta["config"]["experiment"] == "table3_2b"
        assert meta["config"]["scenario"]["T"] == 2.0
        assert {"numpy", "scipy", "numba", "hydra-core"} <= set(meta["packages"])
        assert meta["git_commit"] and meta["created"] and meta["slipplan_version"]
        assert meta["machine"] == platform.machine()
        assert meta["blas"] and all(b["architecture"] for b in meta["blas"])


def test_the_same_config_twice_gives_identical_numbers(two_runs):
    a, b = two_runs
    assert a.name == b.name
    for name in ("trajectory", "iterations", "summary"):
        ta = pq.read_table(a / f"{name}.parquet").to_pandas()
        tb = pq.read_table(b / f"{name}.parquet").to_pandas()
        cols = [c for c in ta.columns if c not in TIMINGS]
        pd.testing.assert_frame_equal(ta[cols], tb[cols], check_exact=True)


def test_a_bad_config_fails_at_once_and_writes_nothing(tmp_path):
    for override, key in (("scenario.T=-1", "scenario.T"), ("planner.tol=abc", "planner.tol")):
        res = slipplan(override, f"output_root={tmp_path / 'out'}")
        assert res.returncode != 0
        assert key in res.stderr + res.stdout
    assert not (tmp_path / "out").exists()
