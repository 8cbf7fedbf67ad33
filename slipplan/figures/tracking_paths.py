"""The paths of chosen tracking cases, one row per case, each titled with what it shows.

A case is ``<experiment>/<perturbation>`` (noise-free): e.g. ``fig3/mass x1.1``, where feedback
corrects the mismatch, and ``fig3/snow``, where every controller misses.
"""

from __future__ import annotations

import json

import numpy as np
import pandas as pd

from slipplan.analysis.tracking import BASELINE
from slipplan.figures.style import WHEEL_NAMES, caption, legend_right, new_figure, save, short
from slipplan.figures.tracking import controller_style
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.tracking.controllers import in_order, label

#: The cases drawn without ``--case``: one where feedback works, one where every controller misses.
DEFAULT_CASES = ("fig3/mass x1.1", "fig3/snow")
WORKS = 0.5  # feedback "works" if its best terminal error is below this fraction of the open loop's
ROW_HEIGHT = 3.6  # [in]


def parse_cases(value: str | None) -> list[tuple[str, str]]:
    """``--case`` ('fig3/mass x1.1,fig3/snow'; None: DEFAULT_CASES) -> [(experiment, perturbation)]."""
    cases = [c.strip() for c in (value or ",".join(DEFAULT_CASES)).split(",") if c.strip()]
    return [tuple(case.partition("/")[::2]) for case in cases]


def case_rows(table: pd.DataFrame, experiment: str, perturbation: str) -> pd.DataFrame:
    """The noise-free rows of one case, in the controllers' registry order."""
    first = table["trial"] == 1 if "trial" in table else True  # a later trial drives another plan
    cell = table[
        (table["plan_experiment"] == experiment) & (table["perturbation"] == perturbation) & (~table["noisy"])
        & first
    ]  # fmt: skip
    if cell.empty:
        raise ValueError(f"no noise-free cell {experiment!r} / {perturbation!r} in the tracking table")
    order = {name: i for i, name in enumerate(in_order(cell["controller"]))}
    return cell.iloc[np.argsort([order[c] for c in cell["controller"]], kind="stable")]


def verdict(cell: pd.DataFrame) -> str:
    """What the case shows, from its terminal errors: feedback works, every controller misses, or no
    plan gets there (not plannable) and how close the best controller ends."""
    open_loop = cell.loc[cell["controller"] == BASELINE, "position_error"]
    feedback = cell[(cell["controller"] != BASELINE) & np.isfinite(cell["position_error"])]
    opened = f"open loop {short(float(open_loop.iloc[0]))} m" if len(open_loop) else "no open loop"
    if feedback.empty:
        return f"no feedback controller driven ({opened})"
    best = feedback.loc[feedback["position_error"].idxmin()]
    ends = f"best {label(best['controller'])} {short(float(best['position_error']))} m"
    if "plannable" in cell and not cell["plannable"].fillna(False).astype(bool).all():
        return f"target out of reach on the true model (not plannable): {ends}, {opened}"
    if len(open_loop) and best["position_error"] < WORKS * float(open_loop.iloc[0]):
        return f"feedback corrects the mismatch: {ends}, {opened}"
    return f"every controller misses: {ends}, {opened}"


def _draw_case(ax, cell: pd.DataFrame, trajectories: pd.DataFrame) -> None:
    for k, row in enumerate(cell.itertuples()):
        run = trajectories[trajectories["run_id"] == row.run_id]
        if run.empty:  # not in the trajectories (a table of an older version)
            continue
        style, name = controller_style(row.controller), label(row.controller)
        if k == 0:
            ax[0].plot(run["x_ref"], run["y_ref"], color="k", linewidth=2.2, alpha=0.35, label="reference")
        ax[0].plot(run["x"], run["y"], label=f"{name}: {short(row.position_error)} m", **style)
        error = np.hypot(run["x"] - run["x_ref"], run["y"] - run["y_ref"])
        ax[1].semilogy(run["t"], np.maximum(error, 1e-9), **style)
        ax[2].step(run["t"], run["u1"], where="post", **style)
        ax[3].step(run["t"], run["u2"], where="post", **style)
        _draw_learning(ax, row, run, style)


def _draw_learning(ax, row, run: pd.DataFrame, style: dict) -> None:
    """A learning controller's re-plans (where their torques start, on its path) and its identified
    peak friction against t (beside the true surface's, dashed)."""
    if "peak_friction_estimate" not in run or not np.isfinite(run["peak_friction_estimate"]).any():
        return
    log = json.loads(getattr(row, "replan_log", "[]") or "[]")
    starts = [r["effective"] for r in log if r["accepted"] and r["effective"] < len(run)]
    if starts:
        at = run.iloc[starts]
        ax[0].plot(at["x"], at["y"], "x", color=style["color"], markersize=8, markeredgewidth=2,
                   label=f"{label(row.controller)}: re-plan takes over")  # fmt: skip
    ax[4].step(run["t"], run["peak_friction_estimate"], where="post", **style)
    s = SURFACES[row.truth_surface]
    truth = Surface(s.name, s.c1 * getattr(row, "c1_factor", 1.0), s.c2, s.c3).peak_friction
    ax[4].axhline(truth, color="k", linestyle="--", linewidth=1.0, alpha=0.6)


def _label_row(ax, letters: str, experiment: str, perturbation: str) -> None:
    ax[0].set(xlabel="x [m]", ylabel="y [m]")
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].set_title(f"({letters[0]}) paths", loc="left")
    ax[1].set(xlabel="t [s]", ylabel=r"$\|(x,y)-(x,y)_{ref}\|$ [m]")
    ax[1].set_title(f"({letters[1]}) distance from the reference", loc="left")
    for a, letter, wheel, u in zip(ax[2:4], letters[2:4], WHEEL_NAMES, ("$u_1$", "$u_2$"), strict=True):
        a.set(xlabel="t [s]", ylabel=f"{u} [N m]")
        a.set_title(f"({letter}) torque of the {wheel} (held)", loc="left")
    ax[4].set(xlabel="t [s]", ylabel=r"$\mu_{max}$")
    ax[4].set_title(f"({letters[4]}) identified peak friction (dashed: true)", loc="left")
    legend_right(ax[4], handles=ax[0].get_lines(), title="terminal error")


def paths_figure(table: pd.DataFrame, trajectories: pd.DataFrame, cases, out_stem) -> list[str]:
    """One row per case (noise-free): the paths, the distance from the reference against t and the torques
    each controller held; each row titled with the case and what it shows."""
    cells = [(e, p, case_rows(table, e, p)) for e, p in cases]
    fig, ax = new_figure(len(cells), 5, width=23, height=ROW_HEIGHT * len(cells) + 1.0)
    inch = 1 / fig.get_figheight()
    fig.subplots_adjust(left=0.04, right=0.86, top=1 - 0.55 * inch, bottom=0.9 * inch, hspace=0.75,
                        wspace=0.3)  # fmt: skip
    for k, (experiment, perturbation, cell) in enumerate(cells):
        row = ax[5 * k : 5 * k + 5]
        _draw_case(row, cell, trajectories)
        _label_row(row, "abcdefghijklmnopqrstuvwxyz"[5 * k : 5 * k + 5], experiment, perturbation)
        top = row[0].get_position().y1
        plan = f"{experiment}'s plan (made on {cell['plan_surface'].iloc[0]}) driven on {perturbation}"
        fig.text(0.04, top + 0.32 * inch, f"{plan}: {verdict(cell)}", fontsize=10.5, fontweight="bold")
    caption(
        fig,
        f"Noise-free closed loops at Ts = {cells[0][2]['sample_period'].iloc[0] * 1e3:g} ms, every "
        "controller but learning knowing only the nominal model (learning identifies the ground: its "
        "peak friction in the last panel, its re-plans marked x on its path); the legend gives each "
        "terminal position error.",
    )
    return save(fig, out_stem)
