"""The Snakefile's jobs, planned from its ``config``: the runs of each job and what each figure reads.

:func:`plan_workflow` returns plain data; the Snakefile turns it into rules, and the tests check it
in-process. The figure names and the runs each paper figure shows (``figure_runs``) are passed in,
as ``app`` does not import ``figures``.
"""

from __future__ import annotations

import shlex
from dataclasses import dataclass
from pathlib import Path

from slipplan.app.store import RUN_FILES
from slipplan.app.workflow import balanced_chunks, override_value, sweep_index

RUNS = "results/runs"
SHOWN = ("trajectory.parquet", "summary.parquet")  # what a figure reads of a stored run
#: jobs for Table 3's other stop rule and for its optimum: each job is a new process that pays the
#: imports and the loading of the compiled kernels once, so a few runs share one
STOP_RULE_JOBS, OPTIMUM_JOBS = 2, 1
OBSTACLE_SWEEP = "obstacle_figure"  # conf/sweep/obstacle_figure.yaml: drawn beside the paper's Fig. 3


@dataclass(frozen=True)
class RunJob:
    """One ``slipplan-batch`` process: some runs of one sweep, each stored in results/runs/<run_id>/."""

    name: str
    sweep: str
    runs: tuple[dict, ...]

    @property
    def indices(self) -> str:
        return ",".join(str(r["index"]) for r in self.runs)

    @property
    def run_ids(self) -> str:
        return ",".join(r["run_id"] for r in self.runs)

    @property
    def outputs(self) -> list[str]:
        return [f"{RUNS}/{r['run_id']}/{f}" for r in self.runs for f in RUN_FILES]


@dataclass(frozen=True)
class Figure:
    """``slipplan-figure <kind> <options> --out paper_figures/<name>``: a PNG and a PDF from ``inputs``."""

    name: str
    kind: str
    options: tuple[str, ...]
    inputs: tuple[str, ...]
    caption: str  # the report's caption file
    category: str
    label: str = ""  # the report's name for it, where one caption serves several figures

    @property
    def png(self) -> str:
        return f"paper_figures/{self.name}.png"

    @property
    def pdf(self) -> str:
        return f"paper_figures/{self.name}.pdf"

    @property
    def argv(self) -> list[str]:
        return [self.kind, *self.options, "--out", f"paper_figures/{self.name}"]


def figure_command(figures: list[Figure]) -> str:
    """The arguments of one ``slipplan-figure`` process that draws ``figures``, quoted for a shell."""
    return " --then ".join(shlex.join(f.argv) for f in figures)


@dataclass(frozen=True)
class Plan:
    """Every job of the workflow for one config: the runs, the chunked sweeps and the figures."""

    sweep: str
    study: str
    paper: list[dict]  # [{index, run_id, overrides, cost, config}] of the paper sweep
    stop_rule_runs: list[dict]  # Table 3's other stop rule
    optimum: list[dict]  # Table 3's optimum in the same basis
    obstacle: list[dict]  # obstacle_park by each method, for the obstacle figure (with Fig. 3's run)
    run_jobs: list[RunJob]
    run_figures: list[Figure]  # the paper's figures of `rule all`, drawn in one job from the runs
    table_figures: list[Figure]  # Table 3's and the robustness figure, drawn in one job from the tables
    study_chunks: int
    calibration_chunks: int
    tracking_chunks: int
    tracking_set: str  # --set options of slipplan-track
    tracking_case: str

    @property
    def figures(self) -> list[Figure]:
        """Every figure of ``rule all``."""
        return self.run_figures + self.table_figures

    @property
    def run_of(self) -> dict[str, str]:
        """experiment -> run_id of the paper sweep."""
        return experiments(self.paper)

    @property
    def alternatives(self) -> list[str]:
        return [f"{RUNS}/{r['run_id']}/summary.parquet" for r in self.stop_rule_runs + self.optimum]

    @property
    def plan_dirs(self) -> list[str]:
        return [f"{RUNS}/{r['run_id']}" for r in self.paper]

    @property
    def chunks_of(self) -> dict[str, int]:
        """The sweeps stored by chunk, and their number of chunks."""
        return {self.study: self.study_chunks, "calibration": self.calibration_chunks}

    @property
    def aggregates(self) -> list[str]:
        """The tables made from the runs and chunks (each vouches for the files made with it)."""
        return ["results/summary.parquet", "results/table3.parquet", "results/robustness.parquet",
                "results/calibration.parquet", f"results/{self.study}/summary.parquet",
                "results/tracking.parquet", "results/tracking/trajectories.parquet"]  # fmt: skip


def experiments(runs: list[dict]) -> dict[str, str]:
    """experiment -> run_id of ``runs``."""
    return {override_value(r["overrides"], "experiment"): r["run_id"] for r in runs}


def extra_runs(sweep: str, paper: list[dict]) -> list[dict]:
    """The runs of conf/sweep/<sweep>.yaml for the paper sweep's experiments that it does not have itself."""
    run_of, ids = experiments(paper), {r["run_id"] for r in paper}
    runs = sweep_index(sweep)
    return [
        r for r in runs if override_value(r["overrides"], "experiment") in run_of and r["run_id"] not in ids
    ]


def run_jobs(sweep: str, paper: list[dict], stop_rule_runs, optimum, obstacle, paper_jobs: int):
    """The paper runs in ``paper_jobs`` cost-balanced jobs, Table 3's other stop rule in STOP_RULE_JOBS,
    its optimum in OPTIMUM_JOBS and the obstacle figure's runs in one (``slipplan-batch`` runs one
    sweep per process)."""
    groups = (
        [("paper", sweep, job) for job in balanced_chunks(paper, paper_jobs)]
        + [("stop_rules", "stop_rules", job) for job in balanced_chunks(stop_rule_runs, STOP_RULE_JOBS)]
        + [("optimum", "optimum", job) for job in balanced_chunks(optimum, OPTIMUM_JOBS)]
        + [("obstacle", OBSTACLE_SWEEP, job) for job in balanced_chunks(obstacle, 1) if job]
    )
    return [RunJob(f"{label}_runs_{n}", name, tuple(job)) for n, (label, name, job) in enumerate(groups)]


def plan_workflow(config: dict, figure_runs: dict) -> Plan:
    """The jobs for Snakemake's ``config``; :class:`~slipplan.app.config.ConfigError` (one line) for a
    wrong value of any key (:mod:`slipplan.app.workflow_config`), ``tracking_set`` and ``tracking_case``
    checked against conf/track.yaml (:func:`~slipplan.app.track_matrix.matrix_chunks`)."""
    from slipplan.app.track_matrix import matrix_chunks, track_spec
    from slipplan.app.workflow_config import checked_config

    c = checked_config(config)
    tracking = track_spec(list(c.tracking_set))  # before the sweep's index, which may need composing
    paper = sweep_index(c.sweep)
    stop_rule_runs, optimum = extra_runs("stop_rules", paper), extra_runs("optimum", paper)
    obstacle = sweep_index(OBSTACLE_SWEEP) if "fig3" in experiments(paper) else []
    surfaces = {override_value(r["overrides"], "experiment"): r["config"]["surface"]["name"] for r in paper}
    default = (
        c.tracking_case if all(k.split("/")[0] in surfaces for k in c.tracking_case.split(",")) else None
    )
    case = config.get("tracking_case", default)  # the default is checked only where the sweep has its plan
    return Plan(
        sweep=c.sweep,
        study=c.study_sweep,
        paper=paper,
        stop_rule_runs=stop_rule_runs,
        optimum=optimum,
        obstacle=obstacle,
        run_jobs=run_jobs(c.sweep, paper, stop_rule_runs, optimum, obstacle, c.paper_jobs),
        run_figures=paper_figures(experiments(paper), experiments(optimum), figure_runs)
        + obstacle_figure(experiments(paper), obstacle),
        table_figures=[
            table_figure("table3", "results/table3.parquet", "report/table3_figure.rst", "Table 3"),
            table_figure("robustness", "results/robustness.parquet", "report/robustness.rst", "Robustness"),
        ],
        study_chunks=c.study_chunks,
        calibration_chunks=c.calibration_chunks,
        tracking_chunks=matrix_chunks(tracking, surfaces, case, c.tracking_chunks),
        tracking_set=" ".join(f"--set {shlex.quote(o)}" for o in c.tracking_set),
        tracking_case=c.tracking_case,
    )


def run_files(run_ids: list[str]) -> tuple[str, ...]:
    return tuple(f"{RUNS}/{r}/{f}" for r in run_ids for f in SHOWN)


def paper_figures(run_of: dict, optimum_of: dict, figure_runs: dict) -> list[Figure]:
    """Each paper figure whose runs the sweep has (all eight for the paper, fig10 for the ``ci`` sweep)."""
    figures = []
    for name, (shown, overlay) in figure_runs.items():
        if shown not in run_of or (overlay and overlay not in run_of):
            continue
        options = ["--run", f"{RUNS}/{run_of[shown]}"]
        runs = [run_of[shown]]
        for option, run in (("--overlay", run_of.get(overlay)), ("--optimum", optimum_of.get(shown))):
            if run:
                options += [option, f"{RUNS}/{run}"]
                runs.append(run)
        label = name.replace("fig", "Fig. ")
        figures.append(Figure(name, name, tuple(options), run_files(runs), "report/paper_figure.rst",
                              "Figures", label))  # fmt: skip
    return figures


def obstacle_figure(run_of: dict, obstacle: list[dict]) -> list[Figure]:
    """Fig. 3's plan and obstacle_park's by each method, with the disc ([] without those runs)."""
    if not obstacle:
        return []
    runs = [run_of["fig3"], *(r["run_id"] for r in obstacle)]
    options = ("--runs", *(f"{RUNS}/{r}" for r in runs))
    return [Figure("obstacles", "obstacles", options, run_files(runs), "report/obstacles.rst", "Obstacles")]


def table_figure(name: str, table: str, caption: str, category: str) -> Figure:
    return Figure(name, name, ("--table", table), (table,), caption, category)


def accrual_figure(plan: Plan) -> Figure:
    """Where the slip accrues in Table 3's runs without a secondary task and with the slip task."""
    runs = [r for e, r in plan.run_of.items() if e.startswith("table3_") and not e.endswith("_energy")]
    options = ("--runs", *(f"{RUNS}/{r}" for r in runs))
    return Figure("slip_accrual", "slip_accrual", options, run_files(runs), "report/slip_accrual.rst",
                  "Calibration")  # fmt: skip


def calibration_figure() -> Figure:
    table = "results/calibration.parquet"
    return table_figure("calibration", table, "report/calibration.rst", "Calibration")


def study_figure(plan: Plan) -> Figure:
    name = "study_integrals" if plan.study == "study" else f"{plan.study}_integrals"
    summary = f"results/{plan.study}/summary.parquet"
    return Figure(name, "study", ("--summary", summary), (summary,), "report/study.rst", "Study")


def tracking_figures(plan: Plan) -> list[Figure]:
    table, trajectories = "results/tracking.parquet", "results/tracking/trajectories.parquet"
    options = ("--table", table, "--trajectories", trajectories, "--case", plan.tracking_case)
    paths = Figure("tracking_paths", "tracking_paths", options, (table, trajectories),
                   "report/tracking_paths.rst", "Tracking")  # fmt: skip
    names = ("tracking", "tracking_detail", "tracking_trials")
    return [*(table_figure(n, table, f"report/{n}.rst", "Tracking") for n in names), paths]


def optional_figures(plan: Plan) -> dict[str, list[Figure]]:
    """The figures of each optional product, by the table that it makes: the study, the calibration
    (`snakemake --cores 2 calibration`) and the tracking matrix."""
    return {
        f"results/{plan.study}/summary.parquet": [study_figure(plan)],
        "results/calibration.parquet": [calibration_figure(), accrual_figure(plan)],
        "results/tracking.parquet": tracking_figures(plan),
    }


def all_targets(plan: Plan, exists=Path.exists) -> list[str]:
    """``rule all``: the paper's tables and figures, and each optional product's figures once its
    table exists, so that ``snakemake --report`` has every figure there is."""
    return [
        "results/summary.parquet",
        *(f"results/table3.{ext}" for ext in ("parquet", "csv", "md")),
        "results/robustness.parquet",
        *(path for f in plan.figures for path in (f.png, f.pdf)),
        *(f.png for table, figures in optional_figures(plan).items() if exists(Path(table)) for f in figures),
    ]


def done_message(plan: Plan, exists=Path.exists) -> str | None:
    """What a finished workflow made, or None if it made none of the aggregates."""
    made = [p for p in plan.aggregates if exists(Path(p))]
    if not made:
        return None
    return (
        "slipplan: done. " + ", ".join(made) + "; figures: paper_figures/; every run: results/runs/."
        "\n  An HTML report with the figures and their captions: snakemake --report report.html"
    )
