"""``slipplan-aggregate``: combine stored runs into study tables (no re-solving).

slipplan-aggregate summary --out results/summary.parquet results/runs/*/summary.parquet
slipplan-aggregate table3 --summary results/summary.parquet --out-prefix results/table3
slipplan-aggregate robustness --out results/robustness.parquet results/runs/<run_id> ...
slipplan-aggregate obstacles --out-prefix results/obstacles/outcomes results/obstacles/summary.parquet
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import pandas as pd

from slipplan.analysis.table3 import comparison, to_markdown
from slipplan.app.atomic import write_atomic
from slipplan.app.integrity import read_provenance
from slipplan.app.store import provenance, write_parquet


def combine(paths: list[str]) -> pd.DataFrame:
    frames = [pd.read_parquet(p) for p in paths]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def inputs_provenance(inputs: list[str]) -> dict:
    meta = provenance({"inputs": [str(p) for p in inputs]})
    meta["input_commits"] = sorted({read_provenance(p)["git_commit"] for p in inputs})
    return meta


def robustness_table(run_dirs: list[str]) -> pd.DataFrame:
    """One row per stored plan x executed surface or perturbation (slipplan.analysis.robustness)."""
    from omegaconf import OmegaConf

    from slipplan.analysis.robustness import robustness_rows
    from slipplan.app.config import to_run_spec

    rows = []
    for run_dir in map(Path, run_dirs):
        spec = to_run_spec(OmegaConf.load(run_dir / "config.yaml"))
        summary = pd.read_parquet(run_dir / "summary.parquet").iloc[0]
        plan = {"plan_run_id": summary["run_id"], "plan_experiment": summary["experiment"],
                "plan_surface": summary["surface"], "plan_final_error": summary["final_error"]}  # fmt: skip
        lam = np.asarray(summary["lambda"], dtype=float)
        rows += [{**plan, **row} for row in robustness_rows(spec.problem, lam)]
    strings = ["plan_run_id", "plan_experiment", "plan_surface", "executed_surface", "perturbation", "status"]
    return pd.DataFrame(rows).astype(dict.fromkeys(strings, "string"))


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="slipplan-aggregate", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("summary", help="concatenate summary.parquet files")
    s.add_argument("--out", required=True)
    s.add_argument("inputs", nargs="+")
    t = sub.add_parser("table3", help="our Table 3 rows beside the paper's")
    t.add_argument("--summary", required=True)
    t.add_argument("--out-prefix", required=True)
    t.add_argument(
        "--alternatives", nargs="*", default=[], help="summaries of the stop_rules and optimum sweeps"
    )
    c = sub.add_parser("calibration", help="Table 3's 0S rows over the open values (conf/sweep/calibration)")
    c.add_argument("--out-prefix", required=True)
    c.add_argument("inputs", nargs="+", help="summary Parquet files of the calibration runs")
    o = sub.add_parser("obstacles", help="per method: target and margin met (conf/sweep/obstacles)")
    o.add_argument("--out-prefix", required=True)
    o.add_argument("inputs", nargs="+", help="summary Parquet files of the obstacle runs")
    r = sub.add_parser("robustness", help="each stored plan run open loop on every surface and perturbation")
    r.add_argument("--out", required=True)
    r.add_argument("runs", nargs="+", help="run directories (config.yaml + summary.parquet)")
    args = ap.parse_args(argv)
    if args.cmd == "calibration":
        from slipplan.analysis.calibration import calibration_table, scores

        table = calibration_table(combine(args.inputs))
        prefix = Path(args.out_prefix)
        ranked = scores(table).sort_values("worst_log_slip_ratio")
        csv = prefix.with_name(prefix.name + "_scores.csv")
        write_atomic(csv, lambda tmp: ranked.to_csv(tmp, index=False))
        write_parquet(table, prefix.with_suffix(".parquet"), inputs_provenance(args.inputs), vouch_for=[csv])
    elif args.cmd == "obstacles":
        from slipplan.analysis.obstacles import obstacle_outcomes, outcomes_markdown

        table, md = obstacle_outcomes(combine(args.inputs)), Path(args.out_prefix).with_suffix(".md")
        write_atomic(md, lambda tmp: Path(tmp).write_text(outcomes_markdown(table)))
        write_parquet(table, md.with_suffix(".parquet"), inputs_provenance(args.inputs), vouch_for=[md])
    elif args.cmd == "robustness":
        paths = [str(Path(d) / "summary.parquet") for d in args.runs]
        write_parquet(robustness_table(args.runs), Path(args.out), inputs_provenance(paths))
    elif args.cmd == "summary":
        df = combine(args.inputs).sort_values("run_id", kind="stable", ignore_index=True)
        write_parquet(df, Path(args.out), inputs_provenance(args.inputs))
    else:
        alternatives = combine(args.alternatives) if args.alternatives else None
        table = comparison(pd.read_parquet(args.summary), alternatives)
        prefix = Path(args.out_prefix)
        csv, md = prefix.with_suffix(".csv"), prefix.with_suffix(".md")
        write_atomic(csv, lambda tmp: table.to_csv(tmp, index=False))
        write_atomic(md, lambda tmp: Path(tmp).write_text(to_markdown(table)))
        meta = inputs_provenance([args.summary, *args.alternatives])
        write_parquet(
            table, prefix.with_suffix(".parquet"), meta, vouch_for=[csv, md]
        )  # last: vouches for both


if __name__ == "__main__":
    main()
