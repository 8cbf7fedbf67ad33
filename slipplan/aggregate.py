"""``slipplan-aggregate``: combine stored runs into study tables (no re-solving).

slipplan-aggregate summary --out results/summary.parquet results/runs/*/summary.parquet
slipplan-aggregate table3 --summary results/summary.parquet --out-prefix results/table3
"""

from __future__ import annotations

import argparse
from pathlib import Path

import pandas as pd

from slipplan.atomic import write_atomic
from slipplan.store import provenance, read_provenance, write_parquet
from slipplan.table3 import comparison, to_markdown


def combine(paths: list[str]) -> pd.DataFrame:
    frames = [pd.read_parquet(p) for p in paths]
    return pd.concat(frames, ignore_index=True) if frames else pd.DataFrame()


def inputs_provenance(inputs: list[str]) -> dict:
    meta = provenance({"inputs": [str(p) for p in inputs]})
    meta["input_commits"] = sorted({read_provenance(p)["git_commit"] for p in inputs})
    return meta


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(prog="slipplan-aggregate", description=__doc__)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("summary", help="concatenate summary.parquet files")
    s.add_argument("--out", required=True)
    s.add_argument("inputs", nargs="+")
    t = sub.add_parser("table3", help="our Table 3 rows beside the paper's")
    t.add_argument("--summary", required=True)
    t.add_argument("--out-prefix", required=True)
    args = ap.parse_args(argv)
    if args.cmd == "summary":
        df = combine(args.inputs).sort_values("run_id", kind="stable", ignore_index=True)
        write_parquet(df, Path(args.out), inputs_provenance(args.inputs))
    else:
        table = comparison(pd.read_parquet(args.summary))
        prefix = Path(args.out_prefix)
        write_parquet(table, prefix.with_suffix(".parquet"), inputs_provenance([args.summary]))
        write_atomic(prefix.with_suffix(".csv"), lambda tmp: table.to_csv(tmp, index=False))
        write_atomic(prefix.with_suffix(".md"), lambda tmp: Path(tmp).write_text(to_markdown(table)))


if __name__ == "__main__":
    main()
