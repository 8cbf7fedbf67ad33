"""Two runs of the mismatch matrix side by side: what a change of a tracking key did to each controller.

    snakemake --cores 2 tracking --config tracking_set="tracking.slip_guard=null"
    cp results/tracking.parquet off.parquet
    snakemake --cores 2 tracking
    python scripts/matrix_diff.py off.parquet results/tracking.parquet

For each controller, over the first trials of the plannable cells (noise-free and noisy) of the
first table (with ``--all-trials``, over every trial): how many end more than 1 mm farther or closer
in the second, by how much at most, and how many end within 2 cm in each; then the mean
``guarded_share`` of the second table, over all cells and over the plannable ones.
docs/tracking.md quotes it ("The slip guard"; "The same matrix on another machine", with two
results/tracking_mujoco.parquet).
"""

from __future__ import annotations

import argparse

import pandas as pd

KEY = ["plan_experiment", "perturbation", "noisy", "seed", "controller"]


def trials(path: str, every: bool) -> pd.DataFrame:
    table = pd.read_parquet(path)
    return table if every else table[table["trial"] == 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("before", help="a results/tracking.parquet")
    parser.add_argument("after", help="another, of the same matrix")
    parser.add_argument("--all-trials", action="store_true", help="every trial, not only the first")
    args = parser.parse_args()
    before, after = trials(args.before, args.all_trials), trials(args.after, args.all_trials)
    both = before.merge(after, on=[*KEY, "trial"], suffixes=("_before", "_after"))
    both = both[both["plannable_before"]]
    change = both["position_error_after"] - both["position_error_before"]
    counted = "loops" if args.all_trials else "cells"
    for name, rows in both.assign(change=change).groupby("controller", sort=False):
        within = [int((rows[f"position_error_{t}"] < 0.02).sum()) for t in ("before", "after")]
        farther, closer = max(rows["change"].max(), 0.0), max(-rows["change"].min(), 0.0)
        print(
            f"{name}: {len(rows)} plannable {counted}, {int((rows['change'] > 1e-3).sum())} more than 1 mm "
            f"farther (at most {farther:.2g} m), "
            f"{int((rows['change'] < -1e-3).sum())} closer (at most {closer:.2g} m); "
            f"within 2 cm {within[0]} -> {within[1]}"
        )
    shares = after.groupby("controller", sort=False)["guarded_share"]
    plannable = after[after["plannable"]].groupby("controller", sort=False)["guarded_share"]
    print("guarded_share, all cells:", {c: f"{100 * v:.2g} %" for c, v in shares.mean().items()})
    print("guarded_share, plannable cells:", {c: f"{100 * v:.2g} %" for c, v in plannable.mean().items()})


if __name__ == "__main__":
    main()
