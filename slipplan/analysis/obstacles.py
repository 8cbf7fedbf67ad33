"""Per method, how often a plan around discs met its target and its margin (``sweep=obstacles``).

Read from a summary table (docs/data.md): a run met its target when the stored trajectory ends
within ``tol`` (``final_error < tol``), and its margin when ``min_clearance >= margin`` over the
stored trajectory's integrator steps and samples; ``converged`` requires both (docs/planner.md).
"""

from __future__ import annotations

import pandas as pd

COLUMNS = ("method", "runs", "target_met", "margin_met", "both_met", "converged", "median_energy")


def obstacle_outcomes(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per planning method: runs, and how many met the target, the margin, both; converged."""
    df = summary[summary["margin"].notna()].assign(
        target_met=lambda d: d["final_error"] < d["tol"],
        margin_met=lambda d: d["min_clearance"] >= d["margin"],
    )
    df = df.assign(both_met=df["target_met"] & df["margin_met"])
    table = df.groupby("method", sort=True).agg(
        runs=("run_id", "size"),
        target_met=("target_met", "sum"),
        margin_met=("margin_met", "sum"),
        both_met=("both_met", "sum"),
        converged=("converged", "sum"),
        median_energy=("energy_int", "median"),
    )
    return table.reset_index()[list(COLUMNS)]


def outcomes_markdown(table: pd.DataFrame) -> str:
    """The table as GitHub markdown, energies to 4 digits."""
    lines = ["| " + " | ".join(COLUMNS) + " |", "|" + " --- |" * len(COLUMNS)]
    for row in table.itertuples(index=False):
        *counts, energy = row
        lines.append("| " + " | ".join(str(v) for v in counts) + f" | {energy:.4g} |")
    return "\n".join(lines) + "\n"
