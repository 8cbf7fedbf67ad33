"""The Snakefile: the full DAG, a small real workflow, resume, figure rules on Parquet only."""

import shutil
import subprocess
import sys
from pathlib import Path

import pytest

from slipplan.app.workflow import sweep_index
from slipplan.figures.paper import FIGURE_RUNS

REPO = Path(__file__).resolve().parent.parent
SNAKEMAKE = Path(sys.executable).parent / "snakemake"


def snakemake(*args, cwd, snakefile=REPO / "Snakefile"):
    cmd = [str(SNAKEMAKE), "-s", str(snakefile), "--cores", "2", *args]
    return subprocess.run(cmd, capture_output=True, text=True, cwd=cwd)


def test_dry_run_of_the_full_dag_lists_the_twelve_runs_and_every_figure(tmp_path):
    res = snakemake("-n", cwd=tmp_path)
    assert res.returncode == 0, res.stderr
    out = res.stdout + res.stderr
    for run in sweep_index("paper"):
        assert f"results/runs/{run['run_id']}/summary.parquet" in out
    for figure in FIGURE_RUNS:
        assert f"paper_figures/{figure}.png" in out and f"paper_figures/{figure}.pdf" in out
        assert f"rule figure_{figure}:" in out
    for product in ("results/summary.parquet", "results/table3.md", "results/table3.csv"):
        assert product in out


def test_lint_reports_nothing(tmp_path):
    res = snakemake("--lint", cwd=tmp_path)
    assert res.returncode == 0 and "good condition" in res.stdout + res.stderr


@pytest.fixture(scope="module")
def small_workflow(tmp_path_factory):
    """The two-run `ci` sweep with Table-free targets, from a copy of the Snakefile and the figure
    code (the figure rules track the figure code beside the Snakefile), in a temporary directory."""
    work = tmp_path_factory.mktemp("workflow")
    shutil.copy(REPO / "Snakefile", work / "Snakefile")
    shutil.copytree(REPO / "profiles" / "default", work / "profiles" / "default")
    shutil.copytree(REPO / "slipplan" / "figures", work / "slipplan" / "figures")
    shutil.copytree(REPO / "envs", work / "envs")
    targets = ["results/summary.parquet", "paper_figures/fig10.png"]
    res = snakemake("--config", "sweep=ci", "--", *targets, cwd=work, snakefile=work / "Snakefile")
    assert res.returncode == 0, res.stdout + res.stderr
    return work, targets


def test_a_small_real_workflow_completes(small_workflow):
    work, _ = small_workflow
    import pandas as pd

    summary = pd.read_parquet(work / "results/summary.parquet")
    assert len(summary) == 2 and summary["converged"].all()
    assert (work / "paper_figures/fig10.png").stat().st_size > 10_000


def test_rerunning_a_complete_workflow_does_nothing(small_workflow):
    work, targets = small_workflow
    res = snakemake("-n", "--config", "sweep=ci", "--", *targets, cwd=work, snakefile=work / "Snakefile")
    assert res.returncode == 0
    assert "Nothing to be done" in res.stdout + res.stderr


def test_changed_figure_code_redraws_figures_without_re_solving(small_workflow):
    work, targets = small_workflow
    code = work / "slipplan/figures/style.py"
    code.write_text(code.read_text() + "\n# a change of the figure code\n")
    res = snakemake("-n", "--config", "sweep=ci", "--", *targets, cwd=work, snakefile=work / "Snakefile")
    out = res.stdout + res.stderr
    assert res.returncode == 0 and "rule figure_fig10" in out
    assert "paper_runs" not in out and "rule summary" not in out


def test_a_lost_run_recomputes_only_its_job(small_workflow):
    """Interrupted before the aggregates were built, with one run lost: only its job runs again."""
    work, targets = small_workflow
    runs = sorted((work / "results/runs").iterdir())
    for lost in [runs[0] / "summary.parquet", *(work / t for t in targets)]:
        lost.unlink()
    res = snakemake("-n", "--config", "sweep=ci", "--", *targets, cwd=work, snakefile=work / "Snakefile")
    out = res.stdout + res.stderr
    assert res.returncode == 0
    run_jobs = {line.split()[0] for line in out.splitlines() if line.startswith("paper_runs_")}
    assert len(run_jobs) == 1, out  # one of the two run jobs (a dry run prints its job table twice)
    assert "rule summary:" in out and "rule figure_fig10:" in out
