"""The Snakefile's plan (slipplan.app.dag), checked in-process: its jobs, their files, the figures' inputs."""

import shlex
import subprocess
import sys
from collections import Counter
from pathlib import Path

import pytest

from slipplan.app import dag, resume
from slipplan.app.config import ConfigError
from slipplan.app.store import RUN_FILES
from slipplan.app.workflow import override_value, sweep_experiments
from slipplan.figures import cli
from slipplan.figures.runs import FIGURE_RUNS


@pytest.fixture(scope="module")
def paper():
    return dag.plan_workflow({}, FIGURE_RUNS)


@pytest.fixture(scope="module")
def ci():
    return dag.plan_workflow({"sweep": "ci"}, FIGURE_RUNS)


def runs_of(plan, label):
    return [r["run_id"] for job in plan.run_jobs if job.name.startswith(f"{label}_runs_") for r in job.runs]


def test_each_of_the_twelve_paper_runs_is_in_exactly_one_job(paper):
    assert len(paper.paper) == 12
    assert Counter(runs_of(paper, "paper")) == Counter(r["run_id"] for r in paper.paper)
    assert sorted(paper.run_of) == sorted(sweep_experiments("paper"))


@pytest.mark.parametrize("n_jobs", [1, 3, 5])
def test_paper_jobs_sets_the_number_of_paper_run_jobs(n_jobs):
    plan = dag.plan_workflow({"paper_jobs": n_jobs}, FIGURE_RUNS)
    assert sum(job.name.startswith("paper_runs_") for job in plan.run_jobs) == n_jobs
    assert sorted(runs_of(plan, "paper")) == sorted(r["run_id"] for r in plan.paper)


def test_the_stop_rule_and_optimum_runs_are_each_in_one_job_of_their_sweep(paper):
    assert sum(job.sweep == "stop_rules" for job in paper.run_jobs) == dag.STOP_RULE_JOBS
    assert sum(job.sweep == "optimum" for job in paper.run_jobs) == dag.OPTIMUM_JOBS
    assert sorted(runs_of(paper, "stop_rules")) == sorted(r["run_id"] for r in paper.stop_rule_runs)
    assert sorted(runs_of(paper, "optimum")) == sorted(r["run_id"] for r in paper.optimum)


def test_run_jobs_have_unique_names_and_no_run_is_made_by_two_jobs(paper):
    names = [job.name for job in paper.run_jobs]
    outputs = [path for job in paper.run_jobs for path in job.outputs]
    assert len(set(names)) == len(names) and len(set(outputs)) == len(outputs)


def test_a_run_jobs_outputs_are_every_run_file_of_its_runs_and_its_indices_pick_them(paper):
    for job in paper.run_jobs:
        assert job.outputs == [f"results/runs/{r['run_id']}/{f}" for r in job.runs for f in RUN_FILES]
        assert job.indices.split(",") == [str(r["index"]) for r in job.runs]
        assert job.run_ids.split(",") == [r["run_id"] for r in job.runs]


def test_the_extra_runs_are_of_the_paper_experiments_and_not_paper_runs(paper):
    ids = {r["run_id"] for r in paper.paper}
    for run in paper.stop_rule_runs + paper.optimum:
        assert override_value(run["overrides"], "experiment") in paper.run_of and run["run_id"] not in ids


def test_table3_reads_the_summary_of_every_stop_rule_and_optimum_run(paper):
    made = {path for job in paper.run_jobs for path in job.outputs}
    assert len(paper.alternatives) == len(paper.stop_rule_runs) + len(paper.optimum) > 0
    assert set(paper.alternatives) <= made


def test_the_paper_draws_all_eight_figures_and_both_tables_the_ci_sweep_fig10_and_both_tables(paper, ci):
    assert [f.name for f in paper.figures] == [*FIGURE_RUNS, "obstacles", "table3", "robustness"]
    assert [f.name for f in ci.figures] == ["fig10", "table3", "robustness"]


def shown_runs(plan, figure):
    shown, overlay = FIGURE_RUNS[figure.name]
    optimum = dag.experiments(plan.optimum)
    return (
        [plan.run_of[shown]]
        + ([plan.run_of[overlay]] if overlay else [])
        + ([optimum[shown]] if shown in optimum else [])
    )


@pytest.mark.parametrize("plan", ["paper", "ci"])
def test_each_paper_figures_inputs_are_the_parquet_files_of_the_runs_it_shows(plan, request):
    plan = request.getfixturevalue(plan)
    for figure in (f for f in plan.figures if f.name in FIGURE_RUNS):
        runs = shown_runs(plan, figure)
        assert figure.inputs == tuple(f"results/runs/{r}/{f}" for r in runs for f in dag.SHOWN)
        assert all(path.endswith(".parquet") for path in figure.inputs)
        assert [v for v in figure.options if v.startswith("results/")] == [f"results/runs/{r}" for r in runs]


def test_every_figure_input_is_made_by_a_run_job_or_an_aggregate(paper):
    made = {path for job in paper.run_jobs for path in job.outputs} | set(paper.aggregates)
    for figure in paper.figures + [dag.accrual_figure(paper), dag.calibration_figure()]:
        assert set(figure.inputs) <= made, figure.name
        assert all(path.endswith(".parquet") for path in figure.inputs), figure.name


def test_figures_with_the_optimum_are_fig7_to_fig10(paper):
    with_optimum = [f.name for f in paper.figures if "--optimum" in f.options]
    assert with_optimum == ["fig7", "fig8", "fig9", "fig10"]


def test_the_figure_command_gives_each_figure_its_own_checked_arguments(paper):
    figures = [*paper.figures, *dag.tracking_figures(paper), dag.study_figure(paper)]
    parts = cli.split(shlex.split(dag.figure_command(figures)))
    parsed = [cli.parse(cli.parser(), part) for part in parts]
    assert [(a.figure, a.out) for a in parsed] == [(f.kind, f"paper_figures/{f.name}") for f in figures]
    for args, figure in zip(parsed, figures, strict=True):
        assert all(getattr(args, option) for option in cli.FIGURES[figure.kind].needs)


def test_a_tracking_case_with_a_space_reaches_slipplan_figure_whole():
    plan = dag.plan_workflow({"tracking_case": "table3_2b/mass x1.1"}, FIGURE_RUNS)
    last = cli.split(shlex.split(dag.figure_command(dag.tracking_figures(plan))))[-1]
    assert cli.parse(cli.parser(), last).case == "table3_2b/mass x1.1"


def test_slipplan_figure_refuses_a_figure_without_the_options_it_needs(capsys):
    with pytest.raises(SystemExit) as stop:
        cli.main(["fig3", "--out", "x", cli.THEN, "table3", "--out", "y"])
    assert stop.value.code == 2 and "fig3 needs --run" in capsys.readouterr().err


def test_slipplan_figure_loads_no_pandas_or_matplotlib_before_it_draws():
    code = (
        "import sys; import slipplan.figures.cli as c; c.parser(); "
        "assert not {'pandas', 'matplotlib', 'numpy'} & set(sys.modules), sorted(sys.modules)"
    )
    assert subprocess.run([sys.executable, "-c", code]).returncode == 0


def test_rule_all_has_the_study_figure_only_once_the_study_exists(paper):
    study = dag.study_figure(paper)
    assert study.png not in dag.all_targets(paper, exists=lambda p: False)
    assert study.png in dag.all_targets(paper, exists=lambda p: p == Path(study.inputs[0]))
    everything = dag.all_targets(paper, exists=lambda p: False)
    assert {"results/summary.parquet", "results/table3.md", "results/robustness.parquet"} <= set(everything)
    assert all(f.png in everything and f.pdf in everything for f in paper.figures)


def test_the_aggregates_reported_when_done_are_the_ones_resume_checks(paper):
    checked = resume.checked_files(paper, Path("/nonexistent"))
    assert set(paper.aggregates) <= set(checked)
    message = dag.done_message(paper, exists=lambda p: True)
    assert message.split("; ")[0].removeprefix("slipplan: done. ").split(", ") == paper.aggregates
    assert dag.done_message(paper, exists=lambda p: False) is None


def test_resume_checks_the_summary_of_every_run_of_every_job(paper):
    summaries = {p for job in paper.run_jobs for p in job.outputs if p.endswith("summary.parquet")}
    checked = resume.checked_files(paper, Path("/nonexistent"))
    assert summaries == {p for p in checked if p.startswith("results/runs/")}


def test_resume_checks_every_stored_chunk(paper, tmp_path):
    for chunk in ("study/chunks/0/summary.parquet", "tracking/chunks/1/tracking.parquet"):
        (tmp_path / "results" / chunk).parent.mkdir(parents=True)
        (tmp_path / "results" / chunk).write_bytes(b"")
    checked = resume.checked_files(paper, tmp_path)
    assert {"results/study/chunks/0/summary.parquet", "results/tracking/chunks/1/tracking.parquet"} <= set(
        checked
    )


def test_resume_deletes_a_damaged_run_summary_and_a_dry_run_only_reports_it(paper, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    summary = Path(paper.alternatives[0])
    summary.parent.mkdir(parents=True)
    summary.write_bytes(b"not parquet")
    (said,) = resume.resume_workflow(paper, rules=[], dry_run=True)
    assert f"{summary} is damaged" in said and "without --dry-run" in said and summary.exists()
    (said,) = resume.resume_workflow(paper, rules=[], dry_run=False)
    assert "it will be recomputed" in said and not summary.exists()


def test_an_unknown_sweep_is_a_config_error_naming_it():
    with pytest.raises(ConfigError, match="sweep=papr"):
        dag.plan_workflow({"sweep": "papr"}, FIGURE_RUNS)


def test_the_paper_figures_read_only_runs_so_they_need_no_table(paper, ci):
    for plan in (paper, ci):
        assert all(path.startswith(dag.RUNS) for f in plan.run_figures for path in f.inputs)
        assert [f.name for f in plan.table_figures] == ["table3", "robustness"]


def test_rule_all_has_each_optional_products_figures_once_its_table_exists(paper):
    """So that `snakemake --report` has the study's, the calibration's and the tracking figures once
    they are made (the report has the report() outputs of rule all's DAG only)."""
    optional = {
        "results/study/summary.parquet": ["study_integrals"],
        "results/calibration.parquet": ["calibration", "slip_accrual"],
        "results/tracking.parquet": ["tracking", "tracking_detail", "tracking_trials", "tracking_paths"],
    }
    paper_only = dag.all_targets(paper, exists=lambda p: False)
    for table, names in optional.items():
        targets = dag.all_targets(paper, exists=lambda p, table=table: p == Path(table))
        assert [t for t in targets if t not in paper_only] == [f"paper_figures/{n}.png" for n in names]
    everything = dag.all_targets(paper, exists=lambda p: True)
    assert all(f"paper_figures/{n}.png" in everything for names in optional.values() for n in names)


@pytest.mark.parametrize(
    "config, message",
    [
        ({"tracking_set": "matrix.seed=[1]"}, "matrix.seed: no such setting; did you mean 'seeds'?"),
        ({"tracking_set": "tracking.sample_period=-1"}, "tracking.sample_period: must be"),
        ({"paper_jobs": 0}, "paper_jobs=0: must be a positive integer"),
        ({"study_chunks": "two"}, "study_chunks=two: must be a positive integer"),
        ({"calibration_chunks": 2.5}, "calibration_chunks=2.5: must be a positive integer"),
        ({"tracking_chunks": True}, "tracking_chunks=True: must be a positive integer"),
        ({"tracking_case": "fig3"}, "tracking_case: give <experiment>/<perturbation>"),
        (
            {"tracking_case": "fig3/snoww"},
            "tracking_case: 'snoww' is not a mismatch of the matrix on fig3; did you",
        ),
        (
            {"tracking_chunk": 4},
            "tracking_chunk: no such setting of the workflow; did you mean 'tracking_chunks'?",
        ),
    ],
)
def test_a_wrong_config_value_is_one_config_error_naming_its_key(config, message):
    with pytest.raises(ConfigError) as err:
        dag.plan_workflow(config, FIGURE_RUNS)
    assert str(err.value).startswith(message) and "\n" not in str(err.value)


def test_the_tracking_matrix_is_in_the_chunks_asked_for_and_at_most_one_per_cell(paper):
    assert paper.tracking_chunks == 36  # of 12 x 16 x 3 cells
    small = "matrix.surfaces=[snow] matrix.mass_factor=[] matrix.lateral_attenuation=[] matrix.c1_factor=[]"
    small += " matrix.contact_speed_eps=[] matrix.seeds=[1]"
    ci = dag.plan_workflow({"sweep": "ci", "tracking_set": small, "tracking_chunks": 1000}, FIGURE_RUNS)
    assert ci.tracking_chunks == 2 * 2 * 2  # 2 plans x (nominal, snow) x (no noise, seed 1)
    assert shlex.split(ci.tracking_set)[:2] == ["--set", "matrix.surfaces=[snow]"]


@pytest.mark.parametrize(
    ("argv", "asked"),
    [
        (["snakemake", "-n", "--cores", "2"], True),
        (["snakemake", "--cores", "2", "-np"], True),
        (["snakemake", "--dry-run"], True),
        (["snakemake", "--dryrun", "tracking"], True),
        (["snakemake", "--cores", "2", "-q", "tracking"], False),
        (["snakemake", "-j2", "--config", "sweep=ci"], False),
        (["snakemake", "-nj2"], True),
        (["snakemake", "--dag"], True),
        (["snakemake", "--cores", "2", "--summary"], True),
        (["snakemake", "--touch", "tracking"], True),
        (["snakemake", "--cores", "2", "--rerun-incomplete"], False),
    ],
)
def test_a_call_that_runs_no_job_is_told_from_the_command_line_so_that_resume_deletes_nothing(argv, asked):
    """Snakemake's workflow.dryrun is False while the Snakefile is parsed, also under -n."""
    assert resume.dry_run_asked(argv) is asked
