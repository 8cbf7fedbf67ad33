"""The workflow and a Hydra multirun on a real SLURM cluster: `make test-slurm`.

scripts/slurm/test.sh brings up a single-node cluster (scripts/slurm/up.sh), sets SLURM_CONF and
runs these tests; without a cluster they skip and say why. Every wait has a time limit.
"""

import os
import re
import shutil
import subprocess
import sys
import time
from pathlib import Path

import pandas as pd
import pytest

pytestmark = pytest.mark.slurm

REPO = Path(__file__).resolve().parents[2]
BIN = Path(sys.executable).parent
TIMINGS = {"wall_s", "max_simulation_s"}  # the only columns that may differ between two runs
FAST_STATUS = ["--slurm-init-seconds-before-status-checks", "2"]


@pytest.fixture(scope="module", autouse=True)
def cluster():
    if os.environ.get("SLIPPLAN_SLURM_SKIP"):
        pytest.skip(os.environ["SLIPPLAN_SLURM_SKIP"])
    if not os.environ.get("SLURM_CONF"):
        pytest.skip("no cluster: run `make test-slurm` (it brings one up with scripts/slurm/up.sh)")
    res = subprocess.run(["sinfo", "-h", "-o", "%T"], capture_output=True, text=True, timeout=20)
    if res.returncode != 0 or not re.search(r"idle|mixed|allocated", res.stdout):
        pytest.skip(f"the cluster does not answer: {res.stderr.strip()}")


def workdir(tmp_path: Path) -> Path:
    """A copy of the Snakefile and what its rules read beside it (as tests/test_workflow.py does)."""
    shutil.copy(REPO / "Snakefile", tmp_path / "Snakefile")
    shutil.copytree(REPO / "profiles" / "default", tmp_path / "profiles" / "default")
    shutil.copytree(REPO / "slipplan" / "figures", tmp_path / "slipplan" / "figures")
    shutil.copytree(REPO / "envs", tmp_path / "envs")
    return tmp_path


def snakemake(work: Path, *args, timeout=300):
    cmd = [str(BIN / "snakemake"), "-s", str(work / "Snakefile"), *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=work, timeout=timeout)


def run_tables(root: Path) -> dict[str, pd.DataFrame]:
    """Every stored run's summary and trajectory, timing columns left out."""
    tables = {}
    for run in sorted(p for p in root.iterdir() if p.is_dir()):
        for name in ("summary", "trajectory", "iterations"):
            df = pd.read_parquet(run / f"{name}.parquet")
            tables[f"{run.name}/{name}"] = df[[c for c in df.columns if c not in TIMINGS]]
    return tables


@pytest.fixture(scope="module")
def local_runs(tmp_path_factory):
    work = workdir(tmp_path_factory.mktemp("local"))
    res = snakemake(work, "--cores", "2", "--config", "sweep=ci", "--", "results/summary.parquet")
    assert res.returncode == 0, res.stderr
    return run_tables(work / "results/runs")


def test_the_ci_sweep_through_the_slurm_profile_equals_the_local_run(tmp_path, local_runs):
    work = workdir(tmp_path)
    profile = ["--profile", str(REPO / "profiles/slurm"), *FAST_STATUS]
    res = snakemake(work, *profile, "--config", "sweep=ci", "--", "results/summary.parquet")
    out = res.stdout + res.stderr
    assert res.returncode == 0, out
    job_ids = re.findall(r"submitted with SLURM jobid (\d+)", out)
    assert len(job_ids) == 3, out  # two paper_runs jobs and the summary, each a SLURM job
    assert all((work / ".snakemake/slurm_logs").rglob(f"{j}.log") for j in job_ids)
    cluster = run_tables(work / "results/runs")
    assert cluster.keys() == local_runs.keys()
    for key, table in cluster.items():
        pd.testing.assert_frame_equal(table, local_runs[key], check_exact=True, obj=key)


def test_a_hydra_multirun_through_submitit_writes_the_same_runs(tmp_path, local_runs):
    cmd = [
        str(BIN / "slipplan"), "-m", "hydra/launcher=slurm", "experiment=table3_2b,table3_2b_slip",
        "n_output=101", f"output_root={tmp_path / 'runs'}", f"hydra.sweep.dir={tmp_path / 'multirun'}",
    ]  # fmt: skip
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=tmp_path, timeout=300)
    assert res.returncode == 0, res.stderr
    job_dirs = [p.name for p in (tmp_path / "multirun/.submitit").iterdir()]
    assert any(re.fullmatch(r"\d+_\d+", d) for d in job_dirs), job_dirs  # SLURM array job ids
    cluster = run_tables(tmp_path / "runs")
    assert cluster.keys() == local_runs.keys()  # the same run_ids as the ci sweep
    for key, table in cluster.items():
        pd.testing.assert_frame_equal(table, local_runs[key], check_exact=True, obj=key)


def held_job(timeout=120):
    """The id of the first job SLURM holds (squeue's reason JobHeldUser), or None after `timeout` s."""
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        queue = subprocess.run(
            ["squeue", "-h", "-t", "PD", "-o", "%i %r"], capture_output=True, text=True, timeout=20
        )
        held = [line.split()[0] for line in queue.stdout.splitlines() if line.strip().endswith("JobHeldUser")]
        if held:
            return held[0]
        time.sleep(0.5)
    return None


def test_a_cancelled_cluster_job_is_reported_failed_and_a_rerun_completes(tmp_path):
    """One of the two run jobs is submitted held (sbatch --hold), so it is still queued when scancel
    reaches it however fast the other job runs: cancelling a job that may already have finished would
    make the test depend on timing (with the compiled integrator a ci job ends within seconds of starting)."""
    work = workdir(tmp_path)
    args = ["--profile", str(REPO / "profiles/slurm"), *FAST_STATUS, "--config", "sweep=ci", "--"]
    target = "results/summary.parquet"
    hold = ["--set-resources", "paper_runs_0:slurm_extra='--hold'"]
    cmd = [str(BIN / "snakemake"), "-s", str(work / "Snakefile"), *hold, *args, target]
    proc = subprocess.Popen(cmd, cwd=work, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    job = held_job()
    if job is None:
        proc.kill()
        pytest.fail("no held job reached the queue within 120 s:\n" + proc.communicate()[0])
    subprocess.run(["scancel", job], check=True, timeout=20)
    out, _ = proc.communicate(timeout=240)
    assert proc.returncode != 0 and f"SLURM-job '{job}' failed" in out, out
    assert not (work / target).exists()
    rerun = snakemake(work, *args, target)
    assert rerun.returncode == 0, rerun.stdout + rerun.stderr
    assert len(pd.read_parquet(work / target)) == 2
