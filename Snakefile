# slipplan: the paper's twelve runs, Table 3 and Figs. 3-10 (`snakemake --cores 2`),
# and the study sweep (`snakemake --cores 2 study`).
# Snakemake owns the paths; Hydra (conf/) owns the parameters. Rules only call slipplan's commands.
import os
from pathlib import Path
import sys

from slipplan.figures.paper import FIGURE_RUNS
from slipplan.app.store import RUN_FILES  # what a complete run directory holds
from slipplan.app.workflow import balanced_chunks, override_value, sweep_index

BIN = os.path.dirname(sys.executable)  # the environment snakemake runs in holds the slipplan commands
SWEEP = config.get("sweep", "paper")  # conf/sweep/<SWEEP>.yaml; "ci" is a two-run test workflow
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
STUDY_CHUNKS = int(config.get("study_chunks", 24))
CALIBRATION_CHUNKS = int(config.get("calibration_chunks", 8))
FIGURE_CODE = sorted(str(p) for p in Path(workflow.basedir, "slipplan", "figures").glob("*.py"))
# the figures whose runs this sweep has: all eight for the paper, fig10 for the `ci` sweep
FIGURES = [f for f, runs in FIGURE_RUNS.items() if all(r in RUN_OF for r in runs if r)]

wildcard_constraints:
    chunk=r"\d+",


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


for number, (label, sweep, job) in enumerate(RUN_JOBS):

    rule:
        name:
            f"{label}_runs_{number}"
        output:
            [f"results/runs/{r['run_id']}/{f}" for r in job for f in RUN_FILES],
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
        md=report("results/table3.md", category="Table 3"),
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
            png=report(f"paper_figures/{figure}.png", category="Figures"),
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
        png=report("paper_figures/robustness.png", category="Robustness"),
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


rule calibration_chunk:
    output:
        "results/calibration/chunks/{chunk}.parquet",
    log:
        "logs/calibration/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=CALIBRATION_CHUNKS,
    shell:
        "{params.bin}/slipplan-batch --sweep calibration --chunk {wildcards.chunk} --chunks {params.chunks} "
        "--summary-out {output} > {log} 2>&1"


rule calibration_table:
    input:
        expand("results/calibration/chunks/{chunk}.parquet", chunk=range(CALIBRATION_CHUNKS)),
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
        png=report("paper_figures/calibration.png", category="Calibration"),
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
        png=report("paper_figures/slip_accrual.png", category="Calibration"),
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
        "results/study/summary.parquet",
        "paper_figures/study_integrals.png",


rule study_chunk:
    output:
        "results/study/chunks/{chunk}.parquet",
    log:
        "logs/study/chunk_{chunk}.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
        chunks=STUDY_CHUNKS,
    shell:
        "{params.bin}/slipplan-batch --sweep study --chunk {wildcards.chunk} --chunks {params.chunks} "
        "--summary-out {output} > {log} 2>&1"


rule study_summary:
    input:
        expand("results/study/chunks/{chunk}.parquet", chunk=range(STUDY_CHUNKS)),
    output:
        "results/study/summary.parquet",
    log:
        "logs/study/summary.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-aggregate summary --out {output} {input} > {log} 2>&1"


rule study_figure:
    input:
        summary="results/study/summary.parquet",
        code=FIGURE_CODE,
    output:
        png=report("paper_figures/study_integrals.png", category="Study"),
        pdf="paper_figures/study_integrals.pdf",
    log:
        "logs/figures/study.log",
    conda:
        "envs/slipplan.yaml"
    params:
        bin=BIN,
    shell:
        "{params.bin}/slipplan-figure study --summary {input.summary} --out paper_figures/study_integrals > {log} 2>&1"
