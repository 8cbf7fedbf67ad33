"""Two runs of the mismatch matrix side by side: what a change of a tracking key did to each controller.

    snakemake --cores 2 tracking --config tracking_set="tracking.slip_guard=null"
    cp results/tracking.parquet off.parquet
    snakemake --cores 2 tracking
    python scripts/matrix_diff.py off.parquet results/tracking.parquet

For each controller, over the first trials of the plannable cells (noise-free and noisy) of the
first table: how many end more than 1 mm farther or closer in the second, by how much farther at
most, and how many end within 2 cm in each; then the mean ``guarded_share`` of the second table,
over all cells and over the plannable ones.  docs/tracking.md ("The slip guard") quotes it.
"""

from __future__ import annotations

import argparse

import pandas as pd

KEY = ["plan_experiment", "perturbation", "noisy", "seed", "controller"]


def first_trials(path: str) -> pd.DataFrame:
    table = pd.read_parquet(path)
    return table[table["trial"] == 1]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    parser.add_argument("before", help="a results/tracking.parquet")
    parser.add_argument("after", help="another, of the same matrix")
    args = parser.parse_args()
    before, after = first_trials(args.before), first_trials(args.after)
    both = before.merge(after, on=KEY, suffixes=("_before", "_after"))
    both = both[both["plannable_before"]]
    change = both["position_error_after"] - both["position_error_before"]
    for name, rows in both.assign(change=change).groupby("controller", sort=False):
        within = [int((rows[f"position_error_{t}"] < 0.02).sum()) for t in ("before", "after")]
        print(
            f"{name}: {len(rows)} plannable cells, {int((rows['change'] > 1e-3).sum())} more than 1 mm "
            f"farther (at most {max(rows['change'].max(), 0.0):.2g} m), "
            f"{int((rows['change'] < -1e-3).sum())} closer; within 2 cm {within[0]} -> {within[1]}"
        )
    shares = after.groupby("controller", sort=False)["guarded_share"]
    plannable = after[after["plannable"]].groupby("controller", sort=False)["guarded_share"]
    print("guarded_share, all cells:", {c: f"{100 * v:.2g} %" for c, v in shares.mean().items()})
    print("guarded_share, plannable cells:", {c: f"{100 * v:.2g} %" for c, v in plannable.mean().items()})


if __name__ == "__main__":
    main()
