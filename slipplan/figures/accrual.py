"""Where the slip accrues: S(t)/S(T) of the 0S rows and their task-priority runs."""

from __future__ import annotations

from pathlib import Path

from slipplan.figures.paper import load_run
from slipplan.figures.style import caption, new_figure, save

MODE_COLORS = {("braking", "braking"): "tab:red", ("driving", "braking"): "tab:orange",
               ("braking", "driving"): "tab:purple"}  # fmt: skip


def accrual_figure(run_dirs: list[str], out_stem) -> list[str]:
    """One panel per case: S(t)/S(T) of each run; the final stretch in which a wheel brakes is shaded."""
    runs = [load_run(Path(d)) for d in run_dirs]
    cases = sorted({s["experiment"].split("_energy")[0].split("_slip")[0] for _, s in runs})
    fig, ax = new_figure(2, 2, height=7.5)
    fig.subplots_adjust(bottom=0.13, hspace=0.45)
    for a, case in zip(ax, cases, strict=False):
        for tr, s in (r for r in runs if r[1]["experiment"].startswith(case)):
            share = tr["slip_cum"] / tr["slip_cum"].iloc[-1]
            style = "-" if s["objective"] == "none" else "--"
            a.plot(tr["t"], share, style, color="k" if style == "-" else "tab:blue",
                   label=f"{s['experiment']} (S(T) = {tr['slip_cum'].iloc[-1]:.3g})")  # fmt: skip
            if s["objective"] == "none":
                _shade_final_modes(a, tr)
        a.set_xlabel("t [s]")
        a.set_ylabel("S(t) / S(T)")
        a.set_title(f"{case}: running slip integral", loc="left")
        a.legend(loc="upper left")
    text = (
        r"Share of the slip integral $\int\|A\dot{w}\|^2dt$ accrued by t; shaded: the 0S run's final stretch "
        "in which a wheel brakes (red: both, orange: the left wheel only, purple: the right wheel only)."
    )
    caption(fig, text)
    return save(fig, out_stem)


def _shade_final_modes(ax, tr):
    """Shade the final stretch in which a wheel brakes, one colour per (right, left) wheel modes."""
    modes = list(zip(tr["mode1"].astype(str), tr["mode2"].astype(str), strict=True))
    t = tr["t"].to_numpy()
    end = len(modes) - 1
    while end > 0 and modes[end] in MODE_COLORS:
        start = end
        while start > 0 and modes[start - 1] == modes[end]:
            start -= 1
        ax.axvspan(t[start], t[end], color=MODE_COLORS[modes[end]], alpha=0.15)
        end = start - 1
