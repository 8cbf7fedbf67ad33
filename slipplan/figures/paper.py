"""Figs. 3-10 of Zadarnowska (2016) from stored runs (trajectory.parquet + summary.parquet)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd

from slipplan.figures.runs import FIGURE_RUNS  # noqa: F401  (the figures this module draws)
from slipplan.figures.style import (
    BASELINE_STYLE,
    OPTIMUM_STYLE,
    WHEEL_COLORS,
    WHEEL_NAMES,
    caption,
    figure_legend,
    legend_above,
    new_figure,
    panel_label,
    save,
)

SURFACE_NAMES = {
    "asphalt_dry": "dry asphalt",
    "asphalt_wet": "wet asphalt",
    "cobblestones_wet": "wet cobblestones",
    "snow": "snow",
}
START_UP = 0.01  # fraction of T left out when scaling the slip axes (the start-up from rest has |s_L| ~ 1)
N_HEADINGS = 14  # orientation marks along the path
MODE_MERGE = 0.05  # [m] mode changes closer than this along the path share a label
VISIBLE = 0.01  # the optimal plan is drawn if its torques differ by more than this fraction of their range


def load_run(run_dir: str | Path) -> tuple[pd.DataFrame, pd.Series]:
    run_dir = Path(run_dir)
    return pd.read_parquet(run_dir / "trajectory.parquet"), pd.read_parquet(run_dir / "summary.parquet").iloc[
        0
    ]


TASK_LABELS = {"none": "primary task only", "energy": "with energy task", "slip": "with slip task"}
WHEELS = {"1": WHEEL_NAMES[0], "2": WHEEL_NAMES[1]}  # wheel 1 is the right wheel (Sect. 4)
#: What fig6's mode labels mean (their pair is (right wheel, left wheel), as Eq. 48's rows).
MODES_LEGEND = (
    "(right, left) wheel mode where it changes: b = braking, d = driving; "
    f"(b,b)>(b,d): switches less than {MODE_MERGE * 100:g} cm apart"
)


def _label(summary: pd.Series) -> str:
    return TASK_LABELS[summary["objective"]]


def _wheel_names(cols) -> list[str]:
    """'u1' -> 'u right wheel': the column's quantity and its wheel."""
    return [f"{c[:-1]} {WHEELS[c[-1]]}" for c in cols]


def _differs_visibly(tr: pd.DataFrame, other: pd.DataFrame) -> bool:
    """True if the torques of ``other`` differ from those of ``tr`` by more than VISIBLE of their range."""
    span = max(float(np.ptp(tr[["u1", "u2"]].to_numpy())), 1e-12)
    t = tr["t"].to_numpy()
    gap = max(float(np.max(np.abs(np.interp(t, other["t"], other[c]) - tr[c]))) for c in ("u1", "u2"))
    return gap > VISIBLE * span


def _optimum(run_dir, optimum_dir):
    """(trajectory, summary, drawn) of the optimal plan, or Nones without one."""
    if not optimum_dir:
        return None, None, False
    opt_tr, opt_s = load_run(optimum_dir)
    return opt_tr, opt_s, _differs_visibly(load_run(run_dir)[0], opt_tr)


def _caption_text(figure: str, s: pd.Series, base: pd.Series | None, opt=None, drawn=False) -> str:
    yd = ", ".join(f"{v:.3g}" for v in s["y_target"])
    text = (
        f"{figure.replace('fig', 'Fig. ')}: {SURFACE_NAMES.get(s['surface'], s['surface'])}, $y_d$ = ({yd}), "
        f"T = {s['T']:g} s, objective {s['objective']}, stop rule {s['stop_rule']}; run {s['run_id']}"
    )
    if base is not None:
        text += f"; dashed: primary task only, run {base['run_id']}"
    if opt is not None:
        text += f"; {'dotted' if drawn else 'not drawn (within 1 % of this plan)'}: optimum {opt['run_id']}"
    start_up = r"the start-up from rest ($|s_L|\approx1$ for microseconds) is left out"
    text += f". Slip panels start at t = {START_UP:g} T: {start_up}"
    return text + "."


def _after_start(tr: pd.DataFrame) -> pd.DataFrame:
    return tr[tr["t"] > START_UP * tr["t"].max()]


def draw_path(ax, tr, *, headings=True, modes=False, style=None, label=None):
    ax.plot(tr["x"], tr["y"], color="k", label=label, **(style or {}))
    if headings:
        idx = np.linspace(0, len(tr) - 1, N_HEADINGS).astype(int)
        th = tr["theta"].to_numpy()[idx]
        ax.quiver(
            tr["x"].to_numpy()[idx],
            tr["y"].to_numpy()[idx],
            np.cos(th),
            np.sin(th),
            angles="xy",
            scale_units="width",
            scale=18,
            width=0.004,
            color="tab:green",
            label="orientation",
        )
    if modes:
        _mark_modes(ax, tr)
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_aspect("equal", adjustable="datalim")


def _mark_modes(ax, tr):
    """Write (right, left) wheel modes, b = braking, d = driving, where the pair changes (as in Fig. 6).

    Changes less than MODE_MERGE apart along the path (the start-up from rest switches
    within a microsecond) share one label: "(b,b)>(b,d)>(d,d)".
    """
    code = (tr["mode1"].astype(str).str[0] + "," + tr["mode2"].astype(str).str[0]).to_numpy()
    change = np.flatnonzero(code[1:] != code[:-1]) + 1
    labels: list[list] = []  # [x, y, text]
    for j in [0, *change]:
        x, y = float(tr["x"].iloc[j]), float(tr["y"].iloc[j])
        if labels and np.hypot(x - labels[-1][0], y - labels[-1][1]) < MODE_MERGE:
            labels[-1][2] += f">({code[j]})"
        else:
            labels.append([x, y, f"({code[j]})"])
    for k, (x, y, text) in enumerate(labels):
        ax.annotate(text, (x, y), xytext=(4, 6), textcoords="offset points", fontsize=8, color="tab:purple")
        ax.plot(x, y, "o", ms=4, color="tab:purple", label=MODES_LEGEND if k == 0 else None)


def draw_pair(ax, tr, cols, names, unit, style=None, suffix=""):
    for col, name, color in zip(cols, names, WHEEL_COLORS, strict=True):
        ax.plot(tr["t"], tr[col], color=color, label=f"{name}{suffix}", **(style or {}))
    ax.set_xlabel("t [s]")
    ax.set_ylabel(unit)


def _scale_to(ax, frames, cols):
    vals = np.concatenate([_after_start(f)[c].to_numpy() for f in frames for c in cols])
    lo, hi = np.nanmin(vals), np.nanmax(vals)
    pad = 0.08 * (hi - lo if hi > lo else max(abs(hi), 1e-6))
    ax.set_ylim(lo - pad, hi + pad)


TIME_PANELS = (
    (("u1", "u2"), "$u$ [N m]", "controls"),
    (("s_L1", "s_L2"), "$s_L$ [-]", "longitudinal wheel slips"),
    (("s_S1", "s_S2"), "$s_S$ [-]", "lateral wheel slips (slides)"),
)


def _path_panel(ax, tr, s, base_tr, base_s, *, modes=False, opt_tr=None):
    draw_path(ax, tr, modes=modes, label=_label(s))
    if base_tr is not None:
        draw_path(ax, base_tr, headings=False, style=BASELINE_STYLE, label=_label(base_s))
    if opt_tr is not None:
        draw_path(ax, opt_tr, headings=False, style=OPTIMUM_STYLE, label="optimum")
    panel_label(ax, "a", "platform path X-Y")


def _time_panels(axes, letters, tr, base_tr, suffix="", opt_tr=None):
    """Controls, s_L, s_S against t, the 0S run dashed, the optimum dotted; slip axes past the start-up."""
    frames = [f for f in (tr, base_tr, opt_tr) if f is not None]
    for k, (a, (cols, unit, title)) in enumerate(zip(axes, TIME_PANELS, strict=True)):
        names = _wheel_names(cols)
        shown = (lambda f: f) if k == 0 else _after_start  # slips: the start-up from rest left out
        draw_pair(a, shown(tr), cols, names, unit, suffix=suffix)
        if base_tr is not None:
            draw_pair(
                a, shown(base_tr), cols, names, unit, style=BASELINE_STYLE, suffix=" (primary task only)"
            )
        if opt_tr is not None:
            draw_pair(a, shown(opt_tr), cols, names, unit, style=OPTIMUM_STYLE, suffix=" (optimum)")
        if k > 0:
            _scale_to(a, frames, cols)
        panel_label(a, letters[k], title)


def _legend(fig, path_ax, top: float) -> None:
    """One legend above the panels: the runs' line styles and the heading marks (from the path panel,
    drawn black), the modes of fig6, and the wheels' colours of the time panels."""
    from matplotlib.lines import Line2D

    arrow = Line2D([], [], color="tab:green", marker=r"$\rightarrow$", markersize=14, linestyle="none")
    shown, modes = [], []
    for handle, text in zip(*path_ax.get_legend_handles_labels(), strict=True):
        if text == MODES_LEGEND:
            modes.append((handle, text))
        else:
            shown.append((arrow if text == "orientation" else handle, text))
    shown.sort(key=lambda entry: entry[1] == "orientation")  # the runs first
    shown += [(Line2D([], [], color=c), n) for c, n in zip(WHEEL_COLORS, WHEEL_NAMES, strict=True)]
    figure_legend(fig, *zip(*shown, strict=True), top=top, ncol=len(shown))
    if modes:  # a second line: what fig6's mode labels mean
        figure_legend(fig, *zip(*modes, strict=True), top=top - 0.03, ncol=1)


def _orientation_panel(ax, tr, s, base_tr, base_s, opt_tr) -> None:
    ax.plot(tr["t"], tr["theta"], color="k", label=_label(s))
    if base_tr is not None:
        ax.plot(base_tr["t"], base_tr["theta"], color="k", label=_label(base_s), **BASELINE_STYLE)
    if opt_tr is not None:
        ax.plot(opt_tr["t"], opt_tr["theta"], color="k", label="optimum", **OPTIMUM_STYLE)
    ax.set_xlabel("t [s]")
    ax.set_ylabel(r"$\theta$ [rad]")
    panel_label(ax, "b", "orientation")


VELOCITIES = (("dx", r"$\dot{x}$", "tab:orange"), ("dy", r"$\dot{y}$", "tab:brown"))


def _velocity_panel(ax, tr) -> None:
    """The planar velocities and, on their own axis (one unit per axis), the heading rate."""
    for col, name, color in VELOCITIES:
        ax.plot(tr["t"], tr[col], color=color, label=name)
    ax.set_xlabel("t [s]")
    ax.set_ylabel("velocity [m/s]")
    turn = ax.twinx()
    turn.plot(tr["t"], tr["dtheta"], color="tab:green", label=r"$\dot{\theta}$")
    turn.set_ylabel(r"$\dot{\theta}$ [rad/s]", color="tab:green")
    turn.grid(False)
    legend_above(ax, ncol=3, handles=ax.get_lines() + turn.get_lines())
    panel_label(ax, "f", "platform velocities")


def six_panel(figure: str, run_dir, base_dir=None, out_stem=None, optimum_dir=None) -> list[str]:
    """Figs. 3-8: (a) path, (b) orientation, (c) controls, (d) s_L, (e) s_S, (f) velocities."""
    tr, s = load_run(run_dir)
    base_tr, base_s = load_run(base_dir) if base_dir else (None, None)
    opt_tr, opt_s, drawn = _optimum(run_dir, optimum_dir)
    shown_opt = opt_tr if drawn else None
    fig, ax = new_figure(3, 2)
    top = 0.89 if figure == "fig6" else 0.91  # room for the legend (two lines with fig6's modes)
    fig.subplots_adjust(right=0.93, top=top, bottom=0.12)  # right: panel (f)'s heading-rate axis
    _path_panel(ax[0], tr, s, base_tr, base_s, modes=figure == "fig6", opt_tr=shown_opt)
    _orientation_panel(ax[1], tr, s, base_tr, base_s, shown_opt)
    _time_panels(ax[2:5], "cde", tr, base_tr, opt_tr=shown_opt)
    _velocity_panel(ax[5], tr)
    _legend(fig, ax[0], top=0.995)
    caption(fig, _caption_text(figure, s, base_s, opt_s, drawn))
    return save(fig, out_stem or figure)


def four_panel(figure: str, run_dir, base_dir=None, out_stem=None, optimum_dir=None) -> list[str]:
    """Figs. 9-10: (a) path, (b) controls, (c) s_L, (d) s_S; the 0S run dashed, the optimum dotted."""
    tr, s = load_run(run_dir)
    base_tr, base_s = load_run(base_dir) if base_dir else (None, None)
    opt_tr, opt_s, drawn = _optimum(run_dir, optimum_dir)
    shown_opt = opt_tr if drawn else None
    fig, ax = new_figure(2, 2, height=7.0)
    fig.subplots_adjust(bottom=0.15, top=0.89)
    _path_panel(ax[0], tr, s, base_tr, base_s, opt_tr=shown_opt)
    _time_panels(ax[1:4], "bcd", tr, base_tr, suffix=f" ({_label(s)})", opt_tr=shown_opt)
    _legend(fig, ax[0], top=0.995)
    caption(fig, _caption_text(figure, s, base_s, opt_s, drawn))
    return save(fig, out_stem or figure)


def draw(figure: str, run_dir, base_dir=None, out_stem=None, optimum_dir=None) -> list[str]:
    fn = four_panel if figure in ("fig9", "fig10") else six_panel
    return fn(figure, run_dir, base_dir, out_stem, optimum_dir)
