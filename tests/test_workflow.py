"""The Snakefile: the full DAG, a small real workflow, resume, figure rules on Parquet only."""

import subprocess
import sys
from pathlib import Path

import pytest

from slipplan.app.workflow import sweep_index
from slipplan.figures.paper import FIGURE_RUNS
from tests.conftest import REPO, copy_workflow

SNAKEMAKE = Path(sys.executable).parent / "snakemake"
pytestmark = pytest.mark.e2e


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
    assert "rule paper_figures:" in out and "rule table_figures:" in out  # the figures in two jobs
    for product in ("results/summary.parquet", "results/table3.md", "results/table3.csv"):
        assert product in out


def test_lint_reports_nothing(tmp_path):
    res = snakemake("--lint", cwd=tmp_path)
    assert res.returncode == 0 and "good condition" in res.stdout + res.stderr


@pytest.fixture(scope="module")
def small_workflow(tmp_path_factory):
    """The two-run `ci` sweep with Table-free targets, from a copy of the Snakefile and the figure
    code (the figure rules track the figure code beside the Snakefile), in a temporary directory."""
    work = copy_workflow(tmp_path_factory.mktemp("workflow"))
    targets = ["results/summary.parquet", "paper_figures/fig10.png"]
    res = snakemake("--config", "sweep=ci", "--", *targets, cwd=work, snakefile=work / "Snakefile")
    assert res.returncode == 0, res.stdout + res.stderr
    return work, targets


@pytest.mark.smoke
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
    assert res.returncode == 0 and "rule paper_figures" in out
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
    assert "rule summary:" in out and "rule paper_figures:" in out


SMALL_MATRIX = (
    "tracking_set=matrix.controllers=[open_loop,tvlqr,nmpc] matrix.surfaces=[snow] matrix.mass_factor=[1.1] "
    "matrix.lateral_attenuation=[] matrix.c1_factor=[] matrix.contact_speed_eps=[] matrix.seeds=[1]"
)


def test_the_tracking_workflow_drives_every_plan_and_draws_its_figures(small_workflow):
    import pandas as pd

    work, _ = small_workflow
    config = ("--config", "sweep=ci", SMALL_MATRIX, "tracking_case=table3_2b/mass x1.1")
    res = snakemake(*config, "--", "tracking", cwd=work, snakefile=work / "Snakefile")
    assert res.returncode == 0, res.stdout + res.stderr
    table = pd.read_parquet(work / "results/tracking.parquet")
    # 2 plans x (nominal, snow, mass x1.1) x (no noise, seed 1) x 3 controllers
    assert len(table) == 2 * 3 * 2 * 3 and set(table["controller"]) == {"open_loop", "tvlqr", "nmpc"}
    heavy = table[(table["perturbation"] == "mass x1.1") & ~table["noisy"]].set_index(
        ["plan_experiment", "controller"]
    )
    assert (heavy.xs("nmpc", level=1)["position_error"] < 1e-3).all()
    assert (heavy.xs("open_loop", level=1)["position_error"] > 0.01).all()
    for figure in ("tracking", "tracking_paths"):
        assert (work / f"paper_figures/{figure}.png").stat().st_size > 10_000
    again = snakemake("-n", *config, "--", "tracking", cwd=work, snakefile=work / "Snakefile")
    assert "Nothing to be done" in again.stdout + again.stderr


def test_a_config_error_inside_a_job_reaches_the_console_as_its_one_line(small_workflow):
    """A value only a job can check (a sample period that does not divide the plans' T): the job's
    one-line error, which its shell sends to its log, is on the console too. Last: it redoes chunk 0."""
    work, _ = small_workflow
    config = ("--config", "sweep=ci", SMALL_MATRIX + " tracking.sample_period=0.03", "tracking_chunks=1")
    target = "results/tracking/chunks/0/tracking.parquet"
    res = snakemake(*config, "--", target, cwd=work, snakefile=work / "Snakefile")
    assert res.returncode != 0
    errors = [line for line in res.stderr.splitlines() if line.startswith("slipplan")]
    (error,) = errors  # the ci plans' T is 2 s
    assert error.startswith(
        "slipplan-track: invalid config: tracking.sample_period: must divide the plan's T"
    )
