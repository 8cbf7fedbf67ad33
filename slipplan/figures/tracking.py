"""The closed-loop tracking figures: the mismatch matrix at a glance (controllers x mismatch groups,
over the plannable cells) and in detail (one heat map per controller, every cell, the plannable ones
framed); the paths of chosen cases are in :mod:`slipplan.figures.tracking_paths`.

A cell is *plannable* where the robust planner reaches its target on the true model within the
torque limit (the ``plannable`` column, :mod:`slipplan.analysis.plannable`): there a plan exists,
and a controller's miss is its own.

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
from slipplan.figures.style import caption, figure_legend, new_figure, pretty, save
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
    """The line style of controller ``name``: the baseline grey and dashed, the others a colour each by
    their place in the registry."""
    if name == BASELINE:
        return {"color": PALETTE[0], "linestyle": "--"}
    names = [c for c in CONTROLLERS if c != BASELINE]
    place = names.index(name) if name in names else len(names)
    return {"color": PALETTE[1 + place % (len(PALETTE) - 1)]}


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


def mismatch_group(name: str) -> str:
    """The group of a mismatch in the overview: 'none', 'other surface' or the parameter ('mass', ...)."""
    if name == "none":
        return "none"
    if name in SURFACES:
        return "other surface"
    return name.rpartition(" ")[0] or name


def _clean(table: pd.DataFrame) -> pd.DataFrame:
    """The noise-free rows, each with its plan's name: 'fig3 (asphalt_dry)'."""
    clean = table[~table["noisy"]]
    return clean.assign(plan=clean["plan_experiment"] + " (" + clean["plan_surface"] + ")")


def plannable(table: pd.DataFrame) -> pd.Series:
    """The rows of plannable cells (all rows of a table without the column)."""
    if "plannable" not in table:
        return pd.Series(True, index=table.index)
    return table["plannable"].fillna(False).astype(bool)


def matrix_grids(table: pd.DataFrame) -> dict[str, pd.DataFrame]:
    """controller -> plan x perturbation grid of the noise-free terminal position error [m]."""
    clean = _clean(table)
    plans = list(dict.fromkeys(clean.sort_values("plan_run_id")["plan"]))
    perturbations = sorted(dict.fromkeys(clean["perturbation"]), key=mismatch_order)
    grids = {}
    for name in in_order(clean["controller"]):
        sub = clean[clean["controller"] == name]
        grids[name] = sub.pivot_table(index="plan", columns="perturbation", values="position_error").reindex(
            index=plans, columns=perturbations
        )
    return grids


NO_PLANNABLE = "no plannable cell in the group"
PLANNABLE_FRAME = "plannable: the robust planner reaches the target on the true model within the torque limit"
HATCH = dict(fill=False, hatch="///", edgecolor="0.55", linewidth=0.0)
OWN = "the plan's own surface: its cell is the column 'none'"
OWN_SURFACE = dict(facecolor="0.88", edgecolor="none")
FRAME = dict(fill=False, edgecolor="k", linewidth=1.2)


def overview_grids(table: pd.DataFrame) -> tuple[pd.DataFrame, pd.DataFrame]:
    """(median, maximum) noise-free terminal position error [m]: controller x mismatch group, over the
    plannable cells of the group (NaN: it has none)."""
    clean = _clean(table)
    mismatches = sorted(dict.fromkeys(clean["perturbation"]), key=mismatch_order)
    order = list(dict.fromkeys(map(mismatch_group, mismatches)))
    controllers = in_order(clean["controller"])
    clean = clean[plannable(clean)]
    by = clean.assign(group=clean["perturbation"].map(mismatch_group)).groupby(["controller", "group"])
    return tuple(
        getattr(by["position_error"], how)()
        .unstack()
        .reindex(index=controllers, columns=order)
        .rename(index=label)
        for how in ("median", "max")
    )


def _mark_missing(axis, grid: pd.DataFrame, own: bool) -> None:
    """Grey the NaN cells (``own``: the plan's own surface, its cell is the column 'none'), else hatch
    them (a group without a plannable cell)."""
    from matplotlib.patches import Rectangle

    for i, j in zip(*np.nonzero(~np.isfinite(grid.to_numpy(dtype=float))), strict=True):
        axis.add_patch(Rectangle((j - 0.5, i - 0.5), 1, 1, **(OWN_SURFACE if own else HATCH)))


def _norm(grids) -> LogNorm:
    values = np.concatenate([g.to_numpy(dtype=float).ravel() for g in grids])
    positive = values[np.isfinite(values) & (values > 0)]
    return LogNorm(vmin=max(positive.min(), 1e-6), vmax=positive.max())


def _legend_patches(detail: bool):
    from matplotlib.patches import Patch

    if detail:
        return [Patch(label=PLANNABLE_FRAME, **FRAME), Patch(label=OWN, **OWN_SURFACE)]
    return [Patch(label=NO_PLANNABLE, **HATCH)]


def _unplannable_note(table: pd.DataFrame) -> str:
    cells = _clean(table).drop_duplicates(["plan", "perturbation"])
    missing = int((~plannable(cells)).sum())
    return (
        f"{missing} of {len(cells)} (plan, mismatch) cells are not plannable on the true model within the "
        "torque limit: left out here, shown in tracking_detail"
    )


def first_trial(table: pd.DataFrame) -> pd.DataFrame:
    """The rows of each closed loop's first trial (the later ones are tracking_trials.png's)."""
    return table[table["trial"] == 1] if "trial" in table else table


def tracking_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """At a glance: controller x mismatch group, (a) the median and (b) the maximum terminal error."""
    grids = overview_grids(first_trial(table))
    height = 2.3 + 0.5 * len(grids[0])
    fig, ax = new_figure(1, 2, width=13, height=height)
    fig.subplots_adjust(left=0.11, right=0.9, top=1 - 0.6 / height, bottom=1.45 / height, wspace=0.3)
    norm = _norm(grids)
    for axis, grid, title in zip(ax, grids, ("(a) median", "(b) maximum"), strict=True):
        image = _heatmap(axis, grid, norm, f"{title} terminal position error [m]")
        _mark_missing(axis, grid, own=False)
        axis.set_xticks(range(grid.shape[1]), [pretty(g) for g in grid.columns], rotation=30, ha="right")
    fig.colorbar(image, ax=ax, label="[m] (log scale)", fraction=0.03)
    if any(g.isna().to_numpy().any() for g in grids):
        figure_legend(fig, _legend_patches(False), top=0.995, ncol=1)
    caption(
        fig,
        f"Each paper plan driven in closed loop (Ts = {table['sample_period'].iloc[0] * 1e3:g} ms, no noise) "
        "on a true model with one mismatch; a cell pools the plans and the mismatch values of its group "
        f"that are plannable. {_unplannable_note(table)}.",
    )
    return save(fig, out_stem)


def tracking_detail_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """One panel per controller: plan x mismatch, the noise-free terminal position error (log colour),
    the plannable cells framed."""
    grids = matrix_grids(first_trial(table))
    fig, ax = new_figure(len(grids), 1, width=13, height=4.4 * len(grids) + 0.8)
    fig.subplots_adjust(left=0.2, right=0.9, top=1 - 0.5 / fig.get_figheight(), bottom=0.06, hspace=0.55)
    norm = _norm(grids.values())
    clean = _clean(table)
    framed = clean[plannable(clean)].drop_duplicates(["plan", "perturbation"])
    for axis, (name, grid) in zip(ax, grids.items(), strict=True):
        image = _heatmap(axis, grid, norm, f"{label(name)}: terminal position error [m], no noise")
        _mark_missing(axis, grid, own=True)
        for plan, pert in zip(framed["plan"], framed["perturbation"], strict=True):
            if plan in grid.index and pert in grid.columns:
                axis.add_patch(_frame(grid.index.get_loc(plan), grid.columns.get_loc(pert)))
    fig.colorbar(image, ax=ax, label="terminal position error [m] (log scale)", fraction=0.025)
    figure_legend(fig, _legend_patches(True), top=1.0, ncol=2)
    caption(
        fig,
        f"Each paper plan driven in closed loop (Ts = {table['sample_period'].iloc[0] * 1e3:g} ms) on a true "
        "model with one mismatch, by every controller on every cell; framed: plannable (the robust planner "
        "reaches the target on the true model within the torque limit); unframed: no plan gets there, "
        "the figure is how close the controller ends.",
    )
    return save(fig, out_stem)


def _frame(i: int, j: int):
    from matplotlib.patches import Rectangle

    return Rectangle((j - 0.5, i - 0.5), 1, 1, **FRAME)


def paths_figure(
    table: pd.DataFrame, trajectories: pd.DataFrame, experiment: str, perturbation: str, out_stem
) -> list[str]:
    """The paths of one case: :func:`slipplan.figures.tracking_paths.paths_figure` with one row."""
    from slipplan.figures.tracking_paths import paths_figure as cases_figure

    return cases_figure(table, trajectories, [(experiment, perturbation)], out_stem)
