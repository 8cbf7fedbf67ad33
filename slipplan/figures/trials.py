"""``tracking_trials``: learning across trials, the terminal error against the trial number.

One line per true surface: the largest noise-free terminal position error over the plannable cells
of the matrix on that surface (every paper plan, every mismatch whose true surface it is), for each
controller that drove more than one trial (``matrix.trials``, :mod:`slipplan.tracking.trials`).
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.figures.style import caption, legend_right, new_figure, pretty, save
from slipplan.model.surfaces import SURFACES
from slipplan.tracking.controllers import label

MM = 1e-3


def trial_errors(table: pd.DataFrame) -> pd.DataFrame:
    """controller, truth_surface, trial -> the largest noise-free position error over plannable cells."""
    learned = table.groupby("controller")["trial"].transform("max") > 1
    rows = table[learned & ~table["noisy"] & table["plannable"].astype(bool)]
    worst = rows.groupby(["controller", "truth_surface", "trial"])["position_error"].max()
    return worst.reset_index()


def trials_figure(table: pd.DataFrame, out) -> list[str]:
    errors = trial_errors(table)
    controllers = list(dict.fromkeys(errors["controller"])) or ["(none)"]
    fig, axes = new_figure(1, len(controllers), width=4.2 * len(controllers) + 2.0, height=4.2)
    fig.subplots_adjust(left=0.12, right=0.7, top=0.88, bottom=0.26)
    for ax, name in zip(axes, controllers, strict=True):
        mine = errors[errors["controller"] == name]
        for surface in SURFACES:
            line = mine[mine["truth_surface"] == surface].sort_values("trial")
            if not line.empty:
                ax.semilogy(
                    line["trial"], np.maximum(line["position_error"], 1e-12), "o-", label=pretty(surface)
                )
        ax.axhline(MM, color="0.4", linestyle=":", linewidth=1.0, label="1 mm")
        ax.set_xlabel("trial")
        ax.set_ylabel("largest terminal position error [m]")
        ax.set_title(label(name) if name != "(none)" else "no controller drove several trials", loc="left")
        if not mine.empty:
            ax.set_xticks(sorted(mine["trial"].unique()))
            legend_right(ax)
    caption(fig, "Learning across trials: each trial drives a plan re-made from the start on the model "
                 "identified over the trial before. Per true surface, the largest noise-free terminal "
                 "error over the matrix's plannable cells (every paper plan, every mismatch on that "
                 "surface). Dotted: 1 mm.")  # fmt: skip
    return save(fig, out)
