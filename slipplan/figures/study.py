"""The study figure: the four integrals, iterations and convergence across surfaces and orders."""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.figures.style import INTEGRAL_MATH, INTEGRAL_UNITS_MATH, caption, new_figure, save
from slipplan.model.surfaces import SURFACES
from slipplan.simulation.augmented import INTEGRAL_NAMES

LOG_SCALE = {"energy_int": True, "slip_int": True, "motion_int": False, "smooth_int": True}
PANELS = tuple(  # one line per (objective, order), medians over converged runs
    (key, f"{INTEGRAL_MATH[key]} [{INTEGRAL_UNITS_MATH[key]}]", LOG_SCALE[key]) for key in INTEGRAL_NAMES
)
MARKERS = {"ecsa": "o", "robust": "s", "optimal": "^"}  # one marker per planning method
METHOD_PANELS = (  # one line per planner.method
    ("iterations", "iterations (median)", False),
    ("converged", "converged fraction", False),
)


def study_figure(summary: pd.DataFrame, out_stem) -> list[str]:
    """Median over scenarios and decay rates of each quantity, by surface, one line per (objective, order)."""
    fig, ax = new_figure(2, 3, width=13, height=8.0)
    fig.subplots_adjust(bottom=0.17, hspace=0.55, left=0.07)
    surfaces = [s for s in SURFACES if s in set(summary["surface"])]
    xs = np.arange(len(surfaces))
    df = summary.assign(converged=summary["converged"].astype(float))
    methods = df["method"] if "method" in df else pd.Series("ecsa", index=df.index)
    df = df.assign(method=methods)
    series = df[df["converged"] > 0].groupby(["method", "objective", "fourier_order"], sort=True)
    for n, ((method, objective, order), grp) in enumerate(series):
        offset = 0.5 * (n + 0.5) / series.ngroups - 0.25  # the series side by side within a surface
        for a, (col, label, log) in zip(ax, PANELS, strict=False):
            med = grp.groupby("surface")[col].median().reindex(surfaces)
            a.plot(xs + offset, med.to_numpy(), linestyle="none", marker=MARKERS.get(method, "o"), ms=3,
                   label=f"{method}, {objective}, p={order}")  # fmt: skip
            a.set_ylabel(label)
            a.set_yscale("log" if log else "linear")
    for method, grp in df.groupby("method", sort=True):
        for a, (col, label, _) in zip(ax[len(PANELS) :], METHOD_PANELS, strict=True):
            agg = grp.groupby("surface")[col]
            values = (agg.mean() if col == "converged" else agg.median()).reindex(surfaces)
            a.bar(
                xs + (0.2 if method == "robust" else -0.2),
                values.to_numpy(),
                width=0.4,
                label=f"method={method}",
            )
            a.set_ylabel(label)
    for a, (_, label, _) in zip(ax, PANELS + METHOD_PANELS, strict=True):
        a.set_xticks(xs, surfaces, rotation=35, ha="right")
        a.set_title(label.split(" [")[0] + " by surface (Table 2)", loc="left")
    ax[0].legend(ncol=3)
    ax[len(PANELS)].legend()
    n, n_conv = len(df), int(df["converged"].sum())
    caption(
        fig,
        f"Study sweep: {n} runs, {n_conv} converged. Integrals: medians over the converged runs of each "
        "method (marker), objective and order, scenarios and decay pairs pooled; surfaces are categories.",
    )
    return save(fig, out_stem)
