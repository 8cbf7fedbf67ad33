# slipplan: the paper's twelve runs, Table 3 and Figs. 3-10 (`snakemake --cores 2`),
# the study sweep (`snakemake --cores 2 study`) and closed-loop tracking (`snakemake --cores 2 tracking`).
# Snakemake owns the paths; Hydra (conf/) owns the parameters. Rules only call slipplan's commands.
import os
from pathlib import Path
import sys

from slipplan.app.integrity import remove_damaged
from slipplan.app.resume import clear_stale_locks, outputs_of_missing_inputs, record_owner
from slipplan.app.store import CHUNK_FILES, RUN_FILES  # what a stored chunk, and a run directory, holds
from slipplan.app.track import TRACKING_FILES  # what a chunk of the tracking matrix holds
from slipplan.app.config import ConfigError
from slipplan.app.workflow import CONF_DIR, balanced_chunks, check_sweep, override_value, sweep_index
from slipplan.figures.paper import FIGURE_RUNS

BIN = os.path.dirname(sys.executable)  # the environment snakemake runs in holds the slipplan commands
SWEEP = config.get("sweep", "paper")  # conf/sweep/<SWEEP>.yaml; "ci" is a two-run test workflow
STUDY = config.get("study_sweep", "study")  # `snakemake study` runs conf/sweep/<STUDY>.yaml by chunk
try:
    for name in (SWEEP, STUDY):
        check_sweep(name)
except ConfigError as err:
    print(f"slipplan: invalid config: {err}", file=sys.stderr)
    sys.exit(2)
PAPER = sweep_index(SWEEP)  # [{index, run_id, overrides, cost}]
RUN_OF = {override_value(r["overrides"], "experiment"): r["run_id"] for r in PAPER}  # experiment -> run_id
# Each job is a new process (~3 s of imports), so the twelve runs go in a few cost-balanced jobs.
PAPER_JOBS = balanced_chunks(PAPER, int(config.get("paper_jobs", 3)))
PAPER_IDS = {r["run_id"] for r in PAPER}


def extra_runs(sweep):
    """The runs of conf/sweep/<sweep>.yaml for this sweep's experiments, less the ones it has itself."""
    runs = sweep_index(sweep)
    return [r for r in runs if override_value(r["overrides"], "experiment") in RUN_OF and r["run_id"] not in PAPER_IDS]


# Table 3's gap to the optimum (issue 9): the other stop rule (one slow job each) and the optimum.
STOP_RULE_RUNS = extra_runs("stop_rules")
OPTIMUM = extra_runs("optimum")
OPTIMUM_OF = {override_value(r["overrides"], "experiment"): r["run_id"] for r in OPTIMUM}
RUN_JOBS = (
    [("paper", SWEEP, job) for job in PAPER_JOBS]
    + [("stop_rules", "stop_rules", [r]) for r in STOP_RULE_RUNS]
    + [("optimum", "optimum", job) for job in balanced_chunks(OPTIMUM, 2)]
)
ALTERNATIVES = [f"results/runs/{r['run_id']}/summary.parquet" for r in STOP_RULE_RUNS + OPTIMUM]
STUDY_CHUNKS = int(config.get("study_chunks", 2))  # one per core here; raise it on a cluster
STUDY_FIGURE = "study_integrals" if STUDY == "study" else f"{STUDY}_integrals"
CALIBRATION_CHUNKS = int(config.get("calibration_chunks", 8))
CHUNKS_OF = {STUDY: STUDY_CHUNKS, "calibration": CALIBRATION_CHUNKS}
FIGURE_CODE = sorted(str(p) for p in Path(workflow.basedir, "slipplan", "figures").glob("*.py"))
# the figures whose runs this sweep has: all eight for the paper, fig10 for the `ci` sweep
FIGURES = [f for f, runs in FIGURE_RUNS.items() if all(r in RUN_OF for r in runs if r)]

report: "report/workflow.rst"


wildcard_constraints:
    chunk=r"\d+",
    sweep=r"[A-Za-z0-9_]+",


onstart:
    record_owner(Path(".snakemake"))


onsuccess:
    made = [p for p in ("results/table3.md", "results/summary.parquet", "results/robustness.parquet",
                        f"results/{STUDY}/summary.parquet", "results/calibration.parquet", "results/tracking.parquet")
            if Path(p).exists()]
    if made:
        print("slipplan: done. " + ", ".join(made) + "; figures: paper_figures/; every run: results/runs/."
              "\n  An HTML report with the figures and their captions: snakemake --report report.html", file=sys.stderr)


def figure_inputs(figure):
    shown, overlay = FIGURE_RUNS[figure]
    runs = [RUN_OF[shown]] + ([RUN_OF[overlay]] if overlay else [])
    runs += [OPTIMUM_OF[shown]] if shown in OPTIMUM_OF else []
    return [f"results/runs/{r}/{f}" for r in runs for f in ("trajectory.parquet", "summary.parquet")]


def figure_args(figure):
    shown, overlay = FIGURE_RUNS[figure]
    args = f"--run results/runs/{RUN_OF[shown]}"
    args += f" --overlay results/runs/{RUN_OF[overlay]}" if overlay else ""
    return args + (f" --optimum results/runs/{OPTIMUM_OF[shown]}" if shown in OPTIMUM_OF else "")


rule all:
    input:
        "results/summary.parquet",
        expand("results/table3.{ext}", ext=["parquet", "csv", "md"]),
        expand("paper_figures/{figure}.{ext}", figure=FIGURES, ext=["png", "pdf"]),
        "results/robustness.parquet",
        "paper_figures/robustness.png",
        "paper_figures/table3.png",
        # the study's figure (and so the report's) once the study exists: `snakemake --cores 2 study`
        [f"paper_figures/{STUDY_FIGURE}.png"] if Path(f"results/{STUDY}/summary.parquet").exists() else [],


for number, (label, sweep, job) in enumerate(RUN_JOBS):

    rule:
        name:
            f"{label}_runs_{number}"
        output:  # update(): a rerun keeps the job's sound runs, and slipplan-batch redoes only the others
            [update(f"results/runs/{r['run_id']}/{f}") for r in job for f in RUN_FILES],
        log:
            f"logs/runs/{label}_runs_{number}.log",
        conda:
            "envs/slipplan.yaml"
        params:
            bin=BIN,
            sweep=sweep,
            indices=",".join(str(r["index"]) for r in job),
            expect=",".join(r["run_id"] for r in job),
        shell:
            "{params.bin}/slipplan-batch --sweep {params.sweep} --indices {params.indices} --expect {params.expect} "
            "--output-root results/runs > {log} 2>&1"


rule summary:
    input:
        [f"results/runs/{r['run_id']}/summary.parquet" for r in PAPER],
    output:
        "results/summary.parquet",
    log:
        "logs/summary.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-aggregate summary --out {output} {input} > {log} 2>&1"


rule table3:
    input:
        summary="results/summary.parquet",
        alternatives=ALTERNATIVES,
    output:
        parquet="results/table3.parquet",
        csv="results/table3.csv",
        md=report("results/table3.md", caption="report/table3.rst", category="Table 3"),
    log:
        "logs/table3.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-aggregate table3 --summary {input.summary} --alternatives {input.alternatives} "
        "--out-prefix results/table3 > {log} 2>&1"


for figure in FIGURES:  # one rule per figure, each reading only Parquet files (and the figure code)

    rule:
        name:
            f"figure_{figure}"
        input:
            figure_inputs(figure),
            code=FIGURE_CODE,
        output:
            png=report(f"paper_figures/{figure}.png", caption="report/paper_figure.rst", category="Figures"),
            pdf=f"paper_figures/{figure}.pdf",
        log:
            f"logs/figures/{figure}.log",
        conda:
            "envs/slipplan.yaml"
        params:
            bin=BIN,
            figure=figure,
            runs=figure_args(figure),
        shell:
            "{params.bin}/slipplan-figure {params.figure} {params.runs} --out paper_figures/{params.figure} "
            "> {log} 2>&1"


rule table3_figure:
    input:
        table="results/table3.parquet",
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/table3.png", caption="report/table3_figure.rst", category="Table 3"),
        pdf="paper_figures/table3.pdf",
    log:
        "logs/figures/table3.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-figure table3 --table {input.table} --out paper_figures/table3 > {log} 2>&1"


rule robustness:
    input:
        [f"results/runs/{r['run_id']}/{f}" for r in PAPER for f in ("summary.parquet", "config.yaml")],
    output:
        "results/robustness.parquet",
    log:
        "logs/robustness.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        runs=" ".join(f"results/runs/{r['run_id']}" for r in PAPER),
    shell:
        "{params.bin}/slipplan-aggregate robustness --out {output} {params.runs} > {log} 2>&1"


rule robustness_figure:
    input:
        table="results/robustness.parquet",
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/robustness.png", caption="report/robustness.rst", category="Robustness"),
        pdf="paper_figures/robustness.pdf",
    log:
        "logs/figures/robustness.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-figure robustness --table {input.table} --out paper_figures/robustness > {log} 2>&1"


rule calibration:
    input:
        "results/calibration.parquet",
        "paper_figures/calibration.png",
        "paper_figures/slip_accrual.png",


rule calibration_table:
    input:
        expand("results/calibration/chunks/{chunk}/summary.parquet", chunk=range(CALIBRATION_CHUNKS)),
    output:
        "results/calibration.parquet",
        "results/calibration_scores.csv",
    log:
        "logs/calibration/table.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-aggregate calibration --out-prefix results/calibration {input} > {log} 2>&1"


rule calibration_figure:
    input:
        table="results/calibration.parquet",
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/calibration.png", caption="report/calibration.rst", category="Calibration"),
        pdf="paper_figures/calibration.pdf",
    log:
        "logs/figures/calibration.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-figure calibration --table {input.table} --out paper_figures/calibration > {log} 2>&1"


ACCRUAL = [e for e in RUN_OF if e.startswith("table3_") and not e.endswith("_energy")]  # 0S and 0S+1S_slip


rule slip_accrual_figure:
    input:
        [f"results/runs/{RUN_OF[e]}/{f}" for e in ACCRUAL if e in RUN_OF for f in ("trajectory.parquet", "summary.parquet")],
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/slip_accrual.png", caption="report/slip_accrual.rst", category="Calibration"),
        pdf="paper_figures/slip_accrual.pdf",
    log:
        "logs/figures/slip_accrual.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        runs=" ".join(f"results/runs/{RUN_OF[e]}" for e in ACCRUAL if e in RUN_OF),
    shell:
        "{params.bin}/slipplan-figure slip_accrual --runs {params.runs} --out paper_figures/slip_accrual > {log} 2>&1"


rule study:
    input:
        f"results/{STUDY}/summary.parquet",
        f"paper_figures/{STUDY_FIGURE}.png",


rule sweep_chunk:  # a chunk of a sweep stored by chunk (the study, the calibration): one table per kind
    output:
        [f"results/{{sweep}}/chunks/{{chunk}}/{f}" for f in CHUNK_FILES],
    log:
        "logs/{sweep}/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=lambda wildcards: CHUNKS_OF[wildcards.sweep],
    shell:
        "{params.bin}/slipplan-batch --sweep {wildcards.sweep} --chunk {wildcards.chunk} --chunks {params.chunks} "
        "--chunk-out results/{wildcards.sweep}/chunks/{wildcards.chunk} > {log} 2>&1"


rule study_summary:
    input:
        expand(f"results/{STUDY}/chunks/{{chunk}}/summary.parquet", chunk=range(STUDY_CHUNKS)),
    output:
        f"results/{STUDY}/summary.parquet",
    log:
        f"logs/{STUDY}/summary.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-aggregate summary --out {output} {input} > {log} 2>&1"


rule study_figure:
    input:
        summary=f"results/{STUDY}/summary.parquet",
        code=FIGURE_CODE,
    output:
        png=report(f"paper_figures/{STUDY_FIGURE}.png", caption="report/study.rst", category="Study"),
        pdf=f"paper_figures/{STUDY_FIGURE}.pdf",
    log:
        "logs/figures/study.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        f"{{params.bin}}/slipplan-figure study --summary {{input.summary}} --out paper_figures/{STUDY_FIGURE} > {{log}} 2>&1"


# --- closed-loop tracking: every paper plan x the mismatch matrix of conf/track.yaml ------------
TRACKING_CHUNKS = int(config.get("tracking_chunks", 2))
PLAN_DIRS = [f"results/runs/{r['run_id']}" for r in PAPER]
# overrides of conf/track.yaml for the matrix, e.g. --config tracking_set="matrix.seeds=[1] tracking.sample_period=0.02"
TRACKING_SET = " ".join(f"--set {o}" for o in str(config.get("tracking_set", "")).split())
TRACKING_CASE = config.get("tracking_case", "fig3/snow")  # <experiment>/<perturbation> of tracking_paths.png


rule tracking:
    input:
        "results/tracking.parquet",
        "paper_figures/tracking.png",
        "paper_figures/tracking_paths.png",


rule tracking_chunk:
    input:
        [f"{d}/{f}" for d in PLAN_DIRS for f in ("summary.parquet", "config.yaml")],
        str(CONF_DIR / "track.yaml"),
    output:
        [f"results/tracking/chunks/{{chunk}}/{f}" for f in TRACKING_FILES],
    log:
        "logs/tracking/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=TRACKING_CHUNKS,
        plans=" ".join(PLAN_DIRS),
        overrides=TRACKING_SET,
    shell:
        "{params.bin}/slipplan-track --matrix --chunk {wildcards.chunk} --chunks {params.chunks} {params.overrides} "
        "--out results/tracking/chunks/{wildcards.chunk} {params.plans} > {log} 2>&1"


rule tracking_table:
    input:
        tables=expand("results/tracking/chunks/{chunk}/tracking.parquet", chunk=range(TRACKING_CHUNKS)),
        trajectories=expand("results/tracking/chunks/{chunk}/trajectories.parquet", chunk=range(TRACKING_CHUNKS)),
    output:
        table="results/tracking.parquet",
        trajectories="results/tracking/trajectories.parquet",
    log:
        "logs/tracking/table.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "({params.bin}/slipplan-aggregate summary --out {output.trajectories} {input.trajectories} && "
        "{params.bin}/slipplan-aggregate summary --out {output.table} {input.tables}) > {log} 2>&1"


rule tracking_figures:
    input:
        table="results/tracking.parquet",
        trajectories="results/tracking/trajectories.parquet",
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/tracking.png", caption="report/tracking.rst", category="Tracking"),
        pdf="paper_figures/tracking.pdf",
        paths=report("paper_figures/tracking_paths.png", caption="report/tracking_paths.rst", category="Tracking"),
        paths_pdf="paper_figures/tracking_paths.pdf",
    log:
        "logs/figures/tracking.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        case=TRACKING_CASE,
    shell:
        "({params.bin}/slipplan-figure tracking --table {input.table} --out paper_figures/tracking && "
        "{params.bin}/slipplan-figure tracking_paths --table {input.table} --trajectories {input.trajectories} "
        "--case {params.case:q} --out paper_figures/tracking_paths) > {log} 2>&1"


# --- resuming: last, once every rule is declared ------------------------------------------------
def resume_here():
    """A stale lock removed; every stored file checked, a damaged one deleted so that it is redone."""
    for lock in clear_stale_locks(Path.cwd()):
        print(f"slipplan: removed the lock of a workflow that no longer runs: {lock}", file=sys.stderr)
    runs = [f"results/runs/{r['run_id']}/summary.parquet" for r in PAPER + STOP_RULE_RUNS + OPTIMUM]
    aggregates = ["results/summary.parquet", "results/table3.parquet", "results/robustness.parquet",
                  "results/calibration.parquet", f"results/{STUDY}/summary.parquet", "results/tracking.parquet",
                  "results/tracking/trajectories.parquet"]
    chunks = [str(p) for p in Path("results").glob("*/chunks/*/summary.parquet")]
    chunks += [str(p) for p in Path("results").glob("tracking/chunks/*/tracking.parquet")]
    redo = "a run without --dry-run recomputes it" if workflow.dryrun else "it will be recomputed"
    for path, why in remove_damaged(runs + aggregates + chunks, dry_run=workflow.dryrun):
        print(f"slipplan: {path} is damaged ({why}); {redo}", file=sys.stderr)
    edges = [(list(map(str, r.output)), list(map(str, r.input))) for r in workflow.rules if not r.has_wildcards()]
    produced = lambda path: any(r.is_producer(path) for r in workflow.rules)
    for path in outputs_of_missing_inputs(edges, produced, dry_run=workflow.dryrun):
        print(f"slipplan: {path} depends on a file that is missing; {redo}", file=sys.stderr)


if workflow.is_main_process:
    resume_here()
