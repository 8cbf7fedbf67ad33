"""The workflow's config errors: one line on the console, before any job runs, and nothing stored lost."""

import os
import subprocess
import sys
from pathlib import Path

import pytest

from tests.conftest import copy_workflow

SNAKEMAKE = Path(sys.executable).parent / "snakemake"
pytestmark = pytest.mark.e2e
TYPO = "matrix.seed=[1]"


@pytest.fixture(scope="module")
def stored_chunk(tmp_path_factory):
    """A workflow copy with a chunk of the tracking matrix stored (its bytes and mtime as left)."""
    work = copy_workflow(tmp_path_factory.mktemp("errors"))
    chunk = work / "results/tracking/chunks/0/tracking.parquet"
    chunk.parent.mkdir(parents=True)
    chunk.write_bytes(b"a stored chunk")
    os.utime(chunk, (1_600_000_000, 1_600_000_000))
    return work, chunk


@pytest.mark.parametrize("dry_run", [True, False], ids=["dry-run", "run"])
def test_a_typo_in_tracking_set_is_one_line_before_any_job_and_keeps_the_stored_chunks(stored_chunk, dry_run):
    work, chunk = stored_chunk
    before = chunk.read_bytes(), chunk.stat().st_mtime_ns
    cmd = [str(SNAKEMAKE), "-s", str(work / "Snakefile"), "--cores", "2", *(["-n"] if dry_run else [])]
    cmd += ["tracking", "--config", f"tracking_set={TYPO}"]
    res = subprocess.run(cmd, capture_output=True, text=True, cwd=work)
    out = res.stdout + res.stderr
    assert res.returncode != 0
    errors = [line for line in out.splitlines() if line.startswith("slipplan")]
    assert errors == [
        "slipplan: invalid config: matrix.seed: no such setting; did you mean 'seeds'? (settings: "
        "controllers, surfaces, mass_factor, lateral_attenuation, c1_factor, contact_speed_eps, "
        "position_noise, heading_noise, seeds, trials)"
    ]
    assert "Traceback" not in out and "CalledProcessError" not in out and "localrule" not in out
    assert not (work / "logs").exists() and not (work / "results/runs").exists()  # no job started
    assert (chunk.read_bytes(), chunk.stat().st_mtime_ns) == before
