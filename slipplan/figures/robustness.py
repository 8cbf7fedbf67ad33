"""The open-loop robustness figure: terminal position error of every paper plan."""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm

from slipplan.analysis.robustness import PERTURBATIONS
from slipplan.figures.style import caption, new_figure, pretty, save, short
from slipplan.model.surfaces import SURFACES

CELL_FONT = 9  # [pt] the numbers in the cells


def _heatmap(ax, grid: pd.DataFrame, norm, title: str):
    image = ax.imshow(grid.to_numpy(dtype=float), norm=norm, cmap="viridis", aspect="auto")
    ax.set_xticks(range(grid.shape[1]), [pretty(str(c)) for c in grid.columns], rotation=35, ha="right")
    ax.set_yticks(range(grid.shape[0]), grid.index)
    for (i, j), v in np.ndenumerate(grid.to_numpy(dtype=float)):
        if np.isfinite(v):
            dark = norm(max(v, norm.vmin)) < 0.5  # the lower half of viridis is dark
            ax.text(j, i, short(v), ha="center", va="center", fontsize=CELL_FONT, color="w" if dark else "k")
    ax.set_title(title, loc="left")
    ax.grid(False)
    return image


def robustness_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """(a) plan x executed surface, (b) plan x perturbation of its own surface; |(x, y)(T) - y_d| [m]."""
    fig, ax = new_figure(1, 2, width=15, height=7.0)
    fig.subplots_adjust(left=0.15, right=0.92, bottom=0.2, wspace=0.55)  # row labels: plan (surface)
    table = table.assign(
        plan=table["plan_experiment"] + " (" + table["plan_surface"] + ")"
    )  # its own surface
    plans = list(dict.fromkeys(table["plan"]))
    surfaces = table[table["perturbation"] == "none"].pivot_table(
        index="plan", columns="executed_surface", values="position_error"
    )
    perturbed = table[table["perturbation"] != "none"].pivot_table(
        index="plan", columns="perturbation", values="position_error"
    )
    surfaces = surfaces.reindex(index=plans, columns=[s for s in SURFACES if s in surfaces])
    perturbed = perturbed.reindex(index=plans, columns=[p for p in PERTURBATIONS if p in perturbed])
    values = np.concatenate([surfaces.to_numpy(dtype=float).ravel(), perturbed.to_numpy(dtype=float).ravel()])
    positive = values[np.isfinite(values) & (values > 0)]
    norm = LogNorm(vmin=max(positive.min(), 1e-6), vmax=positive.max())
    _heatmap(ax[0], surfaces, norm, "(a) plan run open loop on each surface")
    image = _heatmap(ax[1], perturbed, norm, "(b) its own surface, with a parameter error")
    fig.colorbar(image, ax=ax, label="terminal position error [m] (log scale)", fraction=0.03)
    text = "Each paper plan (its λ, no re-planning) simulated on another surface or robot; in (a) the cell "
    caption(fig, text + "of a plan's own surface is its planning error. Cells: the error in m.")
    return save(fig, out_stem)
