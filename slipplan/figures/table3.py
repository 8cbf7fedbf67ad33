"""Table 3 as a figure: each run's four integrals, ours beside the paper's, from results/table3.parquet."""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.figures.style import caption, new_figure, save
from slipplan.simulation.augmented import INTEGRAL_LABELS, INTEGRAL_NAMES, INTEGRAL_UNITS


def table3_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """One panel per integral: a pair of bars per Table 3 run, ours and the paper's (log scale)."""
    fig, ax = new_figure(2, 2, width=12, height=8.0)
    fig.subplots_adjust(bottom=0.2, hspace=0.6)
    rows = table[table["status"] != "missing"]
    xs = np.arange(len(rows))
    for a, key in zip(ax, INTEGRAL_NAMES, strict=True):
        a.bar(xs - 0.2, rows[key], width=0.4, label="slipplan", color="tab:blue")
        a.bar(xs + 0.2, rows[f"{key}_paper"], width=0.4, label="paper (Table 3)", color="tab:gray")
        a.set_yscale("log")
        a.set_xticks(xs, rows["experiment"], rotation=35, ha="right")
        a.set_ylabel(f"[{INTEGRAL_UNITS[key]}]")
        a.set_title(INTEGRAL_LABELS[key], loc="left")
    ax[0].legend()
    caption(fig, "Table 3: the four integrals of each run, ours (blue) beside the paper's (grey); "
                 "ratios and the optimum's gaps are in results/table3.md.")  # fmt: skip
    return save(fig, out_stem)
