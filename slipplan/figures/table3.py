"""Table 3 as a figure: each run's four integrals, ours beside the paper's, from results/table3.parquet."""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.figures.style import (
    INTEGRAL_MATH,
    INTEGRAL_UNITS_MATH,
    caption,
    figure_legend,
    log_ticks,
    new_figure,
    save,
)
from slipplan.simulation.augmented import INTEGRAL_NAMES


def table3_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """One panel per integral: a pair of bars per Table 3 run, ours and the paper's (log scale)."""
    fig, ax = new_figure(2, 2, width=12, height=8.0)
    fig.subplots_adjust(bottom=0.17, top=0.91, hspace=0.6)
    rows = table[table["status"] != "missing"]
    xs = np.arange(len(rows))
    for a, key in zip(ax, INTEGRAL_NAMES, strict=True):
        a.bar(xs - 0.2, rows[key], width=0.4, label="slipplan", color="tab:blue")
        a.bar(xs + 0.2, rows[f"{key}_paper"], width=0.4, label="paper (Table 3)", color="tab:gray")
        a.set_yscale("log")
        a.set_xticks(xs, rows["experiment"], rotation=35, ha="right")
        a.set_ylabel(f"[{INTEGRAL_UNITS_MATH[key]}]")
        a.set_title(INTEGRAL_MATH[key], loc="left")
        log_ticks(a)
    figure_legend(fig, *ax[0].get_legend_handles_labels(), top=0.995, ncol=2)
    caption(fig, "Table 3: the four integrals of each run, ours (blue) beside the paper's (grey); "
                 "ratios and the optimum's gaps are in results/table3.md.")  # fmt: skip
    return save(fig, out_stem)
