# slipplan: the paper's twelve runs, Table 3 and Figs. 3-10 (`snakemake --cores 2`),
# the study sweep (`snakemake --cores 2 study`) and closed-loop tracking (`snakemake --cores 2 tracking`).
# Snakemake owns the paths; Hydra (conf/) owns the parameters. Rules only call slipplan's commands;
# which runs each job makes and what each figure reads is planned in slipplan/app/dag.py.
import os
from pathlib import Path
import shlex
import sys

from slipplan.app import dag
from slipplan.app.config import ConfigError
from slipplan.app.resume import dry_run_asked, record_owner, resume_workflow
from slipplan.app.store import CHUNK_FILES, TRACKING_FILES  # what a stored chunk of a sweep, and of the matrix, holds
from slipplan.app.track_matrix import MUJOCO_CASES, MUJOCO_MATRIX
from slipplan.app.workflow import CONF_DIR
from slipplan.figures.runs import FIGURE_RUNS

BIN = os.path.dirname(sys.executable)  # the environment snakemake runs in holds the slipplan commands


def logged(command):
    """A rule's shell ``command`` with all of its output in the job's log; if it fails, the log's last
    line that starts with `slipplan` (a command's one-line error; else the log's last line) goes to
    the console too, and the job exits with the command's code."""
    return command + (
        " > {log} 2>&1 || {{ s=$?; line=$(grep -h '^slipplan' {log} | tail -n 1) || true;"
        ' echo "${{line:-$(tail -n 1 {log})}}" >&2; exit $s; }}'
    )


# --config is checked here, when the Snakefile is parsed (-n too): a wrong value is one line, before any job
try:
    PLAN = dag.plan_workflow(config, FIGURE_RUNS)
except ConfigError as err:
    print(f"slipplan: invalid config: {err}", file=sys.stderr)
    sys.exit(2)
FIGURE_CODE = sorted(str(p) for p in Path(workflow.basedir, "slipplan", "figures").glob("*.py"))
STUDY = PLAN.study
STUDY_FIGURE = dag.study_figure(PLAN)
ACCRUAL_FIGURE = dag.accrual_figure(PLAN)
CALIBRATION_FIGURE = dag.calibration_figure()
TRACKING_FIGURES = dag.tracking_figures(PLAN)


def reported(figures):
    """The PNG (in the report, with its caption) and the PDF of each figure."""
    return [out for f in figures for out in (report(f.png, caption=f.caption, category=f.category,
            labels={"figure": f.label} if f.label else None), f.pdf)]  # fmt: skip


report: "report/workflow.rst"


wildcard_constraints:
    chunk=r"\d+",
    sweep=r"[A-Za-z0-9_]+",


onstart:
    record_owner(Path(".snakemake"))


onsuccess:
    if message := dag.done_message(PLAN):
        print(message, file=sys.stderr)


rule all:
    input:
        dag.all_targets(PLAN),  # with the study, calibration and tracking figures once their tables exist


for job in PLAN.run_jobs:

    rule:
        name:
            job.name
        output:  # update(): a rerun keeps the job's sound runs, and slipplan-batch redoes only the others
            [update(f) for f in job.outputs],
        log:
            f"logs/runs/{job.name}.log",
        conda:
            "envs/slipplan.yaml"
        params:
            bin=BIN,
            sweep=job.sweep,
            indices=job.indices,
            expect=job.run_ids,
        shell:
            logged(
                "{params.bin}/slipplan-batch --sweep {params.sweep} --indices {params.indices} "
                "--expect {params.expect} --output-root results/runs"
            )


rule summary:
    input:
        [f"results/runs/{r['run_id']}/summary.parquet" for r in PLAN.paper],
    output:
        "results/summary.parquet",
    log:
        "logs/summary.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        logged("{params.bin}/slipplan-aggregate summary --out {output} {input}")


rule table3:
    input:
        summary="results/summary.parquet",
        alternatives=PLAN.alternatives,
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
        logged(
            "{params.bin}/slipplan-aggregate table3 --summary {input.summary} --alternatives {input.alternatives} "
            "--out-prefix results/table3"
        )


rule robustness:
    input:
        [f"{d}/{f}" for d in PLAN.plan_dirs for f in ("summary.parquet", "config.yaml")],
    output:
        "results/robustness.parquet",
    log:
        "logs/robustness.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        runs=" ".join(PLAN.plan_dirs),
    shell:
        logged("{params.bin}/slipplan-aggregate robustness --out {output} {params.runs}")


rule paper_figures:  # Figs. 3-10 in one process, from the runs only (and the figure code), beside the slow runs
    input:
        [path for f in PLAN.run_figures for path in f.inputs],
        code=FIGURE_CODE,
    output:
        reported(PLAN.run_figures),
    log:
        "logs/figures/paper.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        figures=dag.figure_command(PLAN.run_figures),
    shell:
        logged("{params.bin}/slipplan-figure {params.figures}")


rule table_figures:  # Table 3's and the robustness figure in one process, from their tables
    input:
        [path for f in PLAN.table_figures for path in f.inputs],
        code=FIGURE_CODE,
    output:
        reported(PLAN.table_figures),
    log:
        "logs/figures/tables.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        figures=dag.figure_command(PLAN.table_figures),
    shell:
        logged("{params.bin}/slipplan-figure {params.figures}")


rule calibration:
    input:
        "results/calibration.parquet",
        CALIBRATION_FIGURE.png,
        ACCRUAL_FIGURE.png,


rule calibration_table:
    input:
        expand("results/calibration/chunks/{chunk}/summary.parquet", chunk=range(PLAN.calibration_chunks)),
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
        logged("{params.bin}/slipplan-aggregate calibration --out-prefix results/calibration {input}")


rule calibration_figures:
    input:
        CALIBRATION_FIGURE.inputs,
        ACCRUAL_FIGURE.inputs,
        code=FIGURE_CODE,
    output:
        reported([CALIBRATION_FIGURE, ACCRUAL_FIGURE]),
    log:
        "logs/figures/calibration.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        figures=dag.figure_command([CALIBRATION_FIGURE, ACCRUAL_FIGURE]),
    threads: 2  # the figures drawn two at a time, after one import
    shell:
        logged("{params.bin}/slipplan-figure --jobs {threads} {params.figures}")


rule study:
    input:
        f"results/{STUDY}/summary.parquet",
        STUDY_FIGURE.png,


rule sweep_chunk:  # a chunk of a sweep stored by chunk (the study, the calibration): one table per kind
    output:
        [f"results/{{sweep}}/chunks/{{chunk}}/{f}" for f in CHUNK_FILES],
    log:
        "logs/{sweep}/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=lambda wildcards: PLAN.chunks_of[wildcards.sweep],
    shell:
        logged(
            "{params.bin}/slipplan-batch --sweep {wildcards.sweep} --chunk {wildcards.chunk} --chunks {params.chunks} "
            "--chunk-out results/{wildcards.sweep}/chunks/{wildcards.chunk}"
        )


rule study_summary:
    input:
        expand(f"results/{STUDY}/chunks/{{chunk}}/summary.parquet", chunk=range(PLAN.study_chunks)),
    output:
        f"results/{STUDY}/summary.parquet",
    log:
        f"logs/{STUDY}/summary.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        logged("{params.bin}/slipplan-aggregate summary --out {output} {input}")


rule study_figure:
    input:
        STUDY_FIGURE.inputs,
        code=FIGURE_CODE,
    output:
        reported([STUDY_FIGURE]),
    log:
        "logs/figures/study.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        figures=dag.figure_command([STUDY_FIGURE]),
    shell:
        logged("{params.bin}/slipplan-figure {params.figures}")


# --- closed-loop tracking: every paper plan x the mismatch matrix of conf/track.yaml ------------
# overrides of conf/track.yaml for the matrix: --config tracking_set="matrix.seeds=[1] tracking.sample_period=0.02"
# tracking_case=<experiment>/<perturbation>[,...] picks the cases of tracking_paths.png
# (fig3/mass x1.1,fig3/snow by default: feedback correcting a mismatch, and a surface where every controller misses)
# tracking_chunks=N (36 by default): chunk k is the k-th of N contiguous blocks of the (plan, cell) list, so that
# an interrupt loses only the running chunks (slipplan/app/track_matrix.py)


rule tracking:
    input:
        "results/tracking.parquet",
        [f.png for f in TRACKING_FIGURES],


rule tracking_chunk:
    input:
        [f"{d}/{f}" for d in PLAN.plan_dirs for f in ("summary.parquet", "config.yaml")],
        str(CONF_DIR / "track.yaml"),
    output:
        [f"results/tracking/chunks/{{chunk}}/{f}" for f in TRACKING_FILES],
    log:
        "logs/tracking/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=PLAN.tracking_chunks,
        plans=" ".join(PLAN.plan_dirs),
        overrides=PLAN.tracking_set,
    shell:
        logged(
            "{params.bin}/slipplan-track --matrix --chunk {wildcards.chunk} --chunks {params.chunks} {params.overrides} "
            "--out results/tracking/chunks/{wildcards.chunk} {params.plans}"
        )


rule tracking_table:
    input:
        tables=expand("results/tracking/chunks/{chunk}/tracking.parquet", chunk=range(PLAN.tracking_chunks)),
        trajectories=expand("results/tracking/chunks/{chunk}/trajectories.parquet", chunk=range(PLAN.tracking_chunks)),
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
        logged(
            "({params.bin}/slipplan-aggregate summary --out {output.trajectories} {input.trajectories} && "
            "{params.bin}/slipplan-aggregate summary --out {output.table} {input.tables})"
        )


rule tracking_figures:
    input:
        [path for f in TRACKING_FIGURES for path in f.inputs],
        code=FIGURE_CODE,
    output:
        reported(TRACKING_FIGURES),
    log:
        "logs/figures/tracking.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        figures=dag.figure_command(TRACKING_FIGURES),
    threads: 2  # the figures drawn two at a time, after one import
    shell:
        logged("{params.bin}/slipplan-figure --jobs {threads} {params.figures}")


# --- resuming: last, once every rule is declared: a stale lock removed, a damaged file deleted ---------
if workflow.is_main_process:
    for message in resume_workflow(PLAN, workflow.rules, dry_run=workflow.dryrun or dry_run_asked(sys.argv)):
        print(message, file=sys.stderr)


# --- closed-loop tracking in MuJoCo: every paper plan at its own mu and c1 x0.9, x1.1, every controller ----
# (the overrides of conf/track.yaml are MUJOCO_MATRIX of slipplan/app/track_matrix.py), in two chunks
MUJOCO_CHUNKS = 2


rule tracking_mujoco:
    input:
        "results/tracking_mujoco.parquet",
        "paper_figures/tracking_mujoco.png",


rule tracking_mujoco_chunk:
    input:
        [f"{d}/{f}" for d in PLAN.plan_dirs for f in ("summary.parquet", "config.yaml")],
        str(CONF_DIR / "track.yaml"),
    output:
        [f"results/tracking_mujoco/chunks/{{chunk}}/{f}" for f in TRACKING_FILES],
    log:
        "logs/tracking_mujoco/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=MUJOCO_CHUNKS,
        plans=" ".join(PLAN.plan_dirs),
        overrides=" ".join(f"--set {shlex.quote(o)}" for o in MUJOCO_MATRIX),
    shell:
        logged(
            "{params.bin}/slipplan-track --matrix --chunk {wildcards.chunk} --chunks {params.chunks} {params.overrides} "
            "--out results/tracking_mujoco/chunks/{wildcards.chunk} {params.plans}"
        )


rule tracking_mujoco_table:
    input:
        tables=expand("results/tracking_mujoco/chunks/{chunk}/tracking.parquet", chunk=range(MUJOCO_CHUNKS)),
        trajectories=expand("results/tracking_mujoco/chunks/{chunk}/trajectories.parquet", chunk=range(MUJOCO_CHUNKS)),
    output:
        table="results/tracking_mujoco.parquet",
        trajectories="results/tracking_mujoco/trajectories.parquet",
    log:
        "logs/tracking_mujoco/table.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        logged(
            "({params.bin}/slipplan-aggregate summary --out {output.trajectories} {input.trajectories} && "
            "{params.bin}/slipplan-aggregate summary --out {output.table} {input.tables})"
        )


rule tracking_mujoco_figure:
    input:
        table="results/tracking_mujoco.parquet",
        trajectories="results/tracking_mujoco/trajectories.parquet",
        code=FIGURE_CODE,
    output:
        "paper_figures/tracking_mujoco.png",
        "paper_figures/tracking_mujoco.pdf",
    log:
        "logs/figures/tracking_mujoco.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        case=shlex.quote(MUJOCO_CASES),
    shell:
        logged(
            "{params.bin}/slipplan-figure tracking_paths --table {input.table} --trajectories {input.trajectories} "
            "--case {params.case} --out paper_figures/tracking_mujoco"
        )
