"""The closed-loop tracking figures: the mismatch matrix and the paths of one telling case.

The controllers, their order and their labels are the registry's
(:mod:`slipplan.tracking.controllers`); a controller's colour is its place there.
"""

from __future__ import annotations

import math

import numpy as np
import pandas as pd
from matplotlib.colors import LogNorm

from slipplan.analysis.tracking import BASELINE
from slipplan.figures.robustness import _heatmap
from slipplan.figures.style import caption, new_figure, save
from slipplan.model.surfaces import SURFACES
from slipplan.tracking.controllers import CONTROLLERS, in_order, label

#: The controllers' colours, in the registry's order (then cycled).
PALETTE = (
    "0.45",
    "tab:blue",
    "tab:red",
    "tab:purple",
    "tab:green",
    "tab:orange",
    "tab:brown",
    "tab:pink",
    "tab:olive",
    "tab:cyan",
)
#: The parameter mismatches (:meth:`slipplan.tracking.truth.Mismatch.label`), after the nominal and
#: the surfaces.
KINDS = ("mass", "k_s", "c1", "eps", "load split")


def controller_style(name: str) -> dict:
    """The line style of controller ``name``: its colour by its place in the registry, the baseline dashed."""
    names = list(CONTROLLERS)
    place = names.index(name) if name in CONTROLLERS else len(names)
    style = {"color": PALETTE[place % len(PALETTE)]}
    return {**style, "linestyle": "--"} if name == BASELINE else style


def mismatch_order(name: str) -> tuple:
    """none, then Table 2's surfaces in its order, then each parameter's values in increasing order."""
    if name == "none":
        return (0, 0, 0.0)
    if name in SURFACES:
        return (1, list(SURFACES).index(name), 0.0)
    kind, _, value = name.rpartition(" ")
    try:
        number = float(value.lstrip("x"))
    except ValueError:
        number = math.inf
    return (2, KINDS.index(kind) if kind in KINDS else len(KINDS), number)


def matrix_grids(table: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """controller -> plan x perturbation grid of the noise-free terminal position error [m]."""
    clean = table[~table["noisy"]].assign(plan=table["plan_experiment"] + " (" + table["plan_surface"] + ")")
    plans = list(dict.fromkeys(clean.sort_values("plan_run_id")["plan"]))
    perturbations = sorted(dict.fromkeys(clean["perturbation"]), key=mismatch_order)
    grids = {}
    for name in in_order(clean["controller"]):
        sub = clean[clean["controller"] == name]
        grids[name] = sub.pivot_table(index="plan", columns="perturbation", values="position_error").reindex(
            index=plans, columns=perturbations
        )
    return grids


def tracking_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """One panel per controller: plan x mismatch, the noise-free terminal position error (log colour)."""
    grids = matrix_grids(table)
    fig, ax = new_figure(len(grids), 1, width=12, height=4.2 * len(grids))
    fig.subplots_adjust(left=0.2, right=0.9, top=0.97, bottom=0.07, hspace=0.55)
    values = np.concatenate([g.to_numpy(dtype=float).ravel() for g in grids.values()])
    positive = values[np.isfinite(values) & (values > 0)]
    norm = LogNorm(vmin=max(positive.min(), 1e-6), vmax=positive.max())
    image = None
    unreachable = table[(~table["noisy"]) & (table["status"] == "unreachable")]
    for axis, (name, grid) in zip(ax, grids.items(), strict=True):
        image = _heatmap(axis, grid, norm, f"{label(name)}: terminal position error [m], no noise")
        marked = unreachable[unreachable["controller"] == name].assign(
            plan=unreachable["plan_experiment"] + " (" + unreachable["plan_surface"] + ")"
        )
        for plan, pert in zip(marked["plan"], marked["perturbation"], strict=True):
            axis.add_patch(_cross(grid.index.get_loc(plan), grid.columns.get_loc(pert)))
    fig.colorbar(image, ax=ax, label="terminal position error [m] (log scale)", fraction=0.025)
    caption(
        fig,
        "Each paper plan driven in closed loop (Ts = "
        f"{table['sample_period'].iloc[0] * 1e3:g} ms) on a true model with one mismatch; "
        "a red frame: the true surface cannot reach the target in T (friction bound).",
    )
    return save(fig, out_stem)


def _cross(i: int, j: int):
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, fill=False, edgecolor="tab:red", linewidth=1.2)


def paths_figure(
    table: pd.DataFrame, trajectories: pd.DataFrame, experiment: str, perturbation: str, out_stem
) -> list[str]:
    """One cell (noise-free): the paths, the tracking error against t and the applied torques."""
    cell = table[
        (table["plan_experiment"] == experiment) & (table["perturbation"] == perturbation) & (~table["noisy"])
    ]
    if cell.empty:
        raise ValueError(f"no noise-free cell {experiment!r} / {perturbation!r} in the tracking table")
    fig, ax = new_figure(2, 2, width=11, height=8)
    reference_drawn = False
    order = {name: i for i, name in enumerate(in_order(cell["controller"]))}
    for row in sorted(cell.itertuples(), key=lambda r: order[r.controller]):
        run = trajectories[trajectories["run_id"] == row.run_id]
        style, name = controller_style(row.controller), label(row.controller)
        if not reference_drawn:
            ax[0].plot(run["x_ref"], run["y_ref"], color="k", linewidth=2.2, alpha=0.35, label="reference")
            reference_drawn = True
        ax[0].plot(run["x"], run["y"], label=f"{name} ({row.position_error:.2g} m)", **style)
        error = np.hypot(run["x"] - run["x_ref"], run["y"] - run["y_ref"])
        ax[1].semilogy(run["t"], np.maximum(error, 1e-9), label=name, **style)
        ax[2].step(run["t"], run["u1"], where="post", label=name, **style)
        ax[3].step(run["t"], run["u2"], where="post", label=name, **style)
    target = cell.iloc[0]
    ax[0].set(
        xlabel="x [m]", ylabel="y [m]", title=f"(a) paths: {experiment} on {perturbation}", aspect="equal"
    )
    ax[1].set(xlabel="t [s]", ylabel="|(x, y) - (x, y)_ref| [m]", title="(b) tracking error")
    ax[2].set(xlabel="t [s]", ylabel="u1 [N m]", title="(c) torque of wheel 1 (held)")
    ax[3].set(xlabel="t [s]", ylabel="u2 [N m]", title="(d) torque of wheel 2 (held)")
    for axis in ax:
        axis.legend()
    caption(
        fig,
        f"{experiment}'s plan (made on {target['plan_surface']}) driven on {perturbation} at Ts = "
        f"{target['sample_period'] * 1e3:g} ms; the legend gives each terminal position error.",
    )
    return save(fig, out_stem)
