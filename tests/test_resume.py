"""Re-running the same command resumes any stop: a kill, Ctrl-C, or a damaged, truncated or deleted file.

Each test takes a small real workflow (two paper runs and a four-run study in two chunks) in a
temporary directory, stops or harms it, re-runs the very same command, and compares every stored
value with an uninterrupted run's.  The uninterrupted run is made once per pytest run; a damage
case starts from a copy of it.
"""

import os
import shutil
import signal
import struct
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

from tests.conftest import copy_workflow

SNAKEMAKE = Path(sys.executable).parent / "snakemake"
TARGETS = ["study", "results/summary.parquet"]
CONFIG = [
    "--config",
    "sweep=ci",
    "study_sweep=ci_study",
    "study_chunks=2",
    "paper_jobs=1",
]  # one job: two runs
WALL = ["wall_s", "max_simulation_s"]
pytestmark = pytest.mark.e2e


def command(work: Path) -> list[str]:
    return [str(SNAKEMAKE), "-s", str(work / "Snakefile"), "--cores", "2", *CONFIG, "--", *TARGETS]


def run(work: Path) -> subprocess.CompletedProcess:
    return subprocess.run(command(work), cwd=work, capture_output=True, text=True)


def values(work: Path) -> dict[str, pd.DataFrame]:
    """Every stored table of the workflow, wall times aside, rows in run_id order."""
    tables = {}
    for path in sorted(work.glob("results/**/*.parquet")):
        frame = pd.read_parquet(path).drop(columns=WALL, errors="ignore")
        if "run_id" in frame:
            frame = frame.sort_values(["run_id", *frame.columns[1:2]], kind="stable", ignore_index=True)
        tables[str(path.relative_to(work))] = frame
    return tables


def assert_same_values(work: Path, reference: dict) -> None:
    mine = values(work)
    assert sorted(mine) == sorted(reference)
    for name, frame in reference.items():
        pd.testing.assert_frame_equal(mine[name], frame, check_exact=True, obj=name)


@pytest.fixture(scope="session")
def clean_workflow(tmp_path_factory) -> Path:
    """The workflow run once, uninterrupted (not to be changed: copy it with :func:`finished_copy`)."""
    work = copy_workflow(tmp_path_factory.mktemp("clean"))
    res = run(work)
    assert res.returncode == 0, res.stdout + res.stderr
    return work


@pytest.fixture(scope="session")
def clean(clean_workflow):
    return values(clean_workflow)


def finished_copy(clean_workflow: Path, tmp_path: Path) -> Path:
    """A copy of the finished workflow, its files' times and Snakemake's records included."""
    work = tmp_path / "work"
    shutil.copytree(clean_workflow, work, symlinks=True)
    return work


def stop_midway(work: Path, sig: int) -> None:
    """Start the workflow and send ``sig`` to it (and its jobs) once a job has started."""
    proc = subprocess.Popen(command(work), cwd=work, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                            start_new_session=True)  # fmt: skip
    deadline = time.monotonic() + 120
    while not list(work.glob("logs/**/*.log")) and time.monotonic() < deadline and proc.poll() is None:
        time.sleep(0.05)
    time.sleep(0.5)
    os.killpg(proc.pid, sig)
    proc.wait(timeout=120)


@pytest.mark.parametrize("sig", [signal.SIGKILL, signal.SIGINT], ids=["SIGKILL", "SIGINT"])
def test_rerunning_the_same_command_after_a_stop_completes_with_the_same_values(workflow_dir, clean, sig):
    work = workflow_dir
    stop_midway(work, sig)
    res = run(work)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "LockException" not in res.stderr and "IncompleteFilesException" not in res.stderr
    assert_same_values(work, clean)


def flip_a_value(path: Path, column: str) -> None:
    """Flip one exponent bit of the middle row's value of ``column`` where it is stored in the file."""
    values = pd.read_parquet(path, columns=[column])[column]
    value = float(values.iloc[len(values) // 2])
    data = bytearray(path.read_bytes())
    at = data.find(struct.pack("<d", value))
    assert at > 0, (path, column)
    data[at + 7] ^= 0x01  # an exponent bit: the value changes by orders of magnitude, the file still reads
    path.write_bytes(bytes(data))


def first(work: Path, pattern: str) -> Path:
    return sorted(work.glob(pattern))[0]


RUN, CHUNK = "results/runs/*/", "results/ci_study/chunks/"
DAMAGE = {
    "truncated paper-run trajectory": lambda w: os.truncate(first(w, RUN + "trajectory.parquet"), 3000),
    "flipped bit in a paper-run summary": lambda w: flip_a_value(
        first(w, RUN + "summary.parquet"), "energy_int"
    ),
    "deleted paper-run iterations": lambda w: first(w, RUN + "iterations.parquet").unlink(),
    "truncated aggregate": lambda w: os.truncate(w / "results/summary.parquet", 100),
    "deleted aggregate": lambda w: (w / "results/ci_study/summary.parquet").unlink(),
    "flipped bit in a chunk trajectory": lambda w: flip_a_value(w / CHUNK / "1/trajectory.parquet", "x"),
    "truncated chunk summary": lambda w: os.truncate(w / CHUNK / "0/summary.parquet", 200),
}


@pytest.mark.parametrize("harm", list(DAMAGE))
def test_a_damaged_file_is_found_and_redone_by_rerunning_the_same_command(
    tmp_path, clean_workflow, clean, harm
):
    work = finished_copy(clean_workflow, tmp_path)
    DAMAGE[harm](work)
    res = run(work)
    assert res.returncode == 0, res.stdout + res.stderr
    assert "it will be recomputed" in res.stderr
    assert_same_values(work, clean)


def test_only_the_damaged_run_of_a_job_is_planned_again(tmp_path, clean_workflow, clean):
    work = finished_copy(clean_workflow, tmp_path)
    runs = sorted(work.glob("results/runs/*/"))
    os.truncate(runs[0] / "trajectory.parquet", 3000)
    kept = {r: (r / "summary.parquet").read_bytes() for r in runs[1:]}
    assert run(work).returncode == 0
    assert all((r / "summary.parquet").read_bytes() == data for r, data in kept.items())
    log = first(work, "logs/runs/*.log").read_text()
    assert log.count("stored and sound, skipped") == len(kept) and f"[1/2] {runs[0].name}" in log
    assert_same_values(work, clean)


def test_a_studys_values_do_not_depend_on_its_number_of_chunks(workflow_dir, clean):
    work = workflow_dir
    one_chunk = [c if not c.startswith("study_chunks=") else "study_chunks=1" for c in command(work)]
    res = subprocess.run(one_chunk, cwd=work, capture_output=True, text=True)
    assert res.returncode == 0, res.stdout + res.stderr
    ours = pd.read_parquet(work / "results/ci_study/summary.parquet").drop(columns=WALL)
    theirs = clean["results/ci_study/summary.parquet"]
    pd.testing.assert_frame_equal(ours.sort_values("run_id", ignore_index=True), theirs, check_exact=True)
