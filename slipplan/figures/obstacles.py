"""The obstacle figure: plans around discs (obstacle_park) beside the plan that ignores them (Fig. 3).

slipplan-figure obstacles --runs results/runs/<fig3> results/runs/<obstacle_park, each method> \
    --out paper_figures/obstacles
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import yaml

from slipplan.figures.paper import load_run
from slipplan.figures.style import caption, new_figure, save

#: Each method's line: ecsa's is wide and light, so that a path robust's (narrow) follows stays visible.
STYLES = {
    "ecsa": {"color": "tab:blue", "linewidth": 4.0, "alpha": 0.45},
    "robust": {"color": "tab:orange", "linewidth": 1.5},
    "optimal": {"color": "tab:green", "linewidth": 1.5},
}


def obstacles_figure(run_dirs: list[str], out_stem) -> list[str]:
    """Left: the paths, the discs (grey) and their margins (dashed); right: the clearance d(t)."""
    runs = [(*load_run(d), _config(d)) for d in run_dirs]
    discs = next(
        (np.asarray(c["scenario"]["obstacles"], float) for _, _, c in runs if c["scenario"].get("obstacles"))
    )
    margin = next(float(s["margin"]) for _, s, _ in runs if np.isfinite(s["margin"]))
    fig, ax = new_figure(1, 2, width=12, height=5.2)
    fig.subplots_adjust(bottom=0.25, wspace=0.28)
    for tr, s, _ in runs:
        around = np.isfinite(s["margin"])
        label = f"{s['method']} around the disc" if around else f"{s['experiment']}: no obstacle task"
        style = STYLES.get(s["method"], {"color": "k"}) if around else {"color": "k", "linestyle": "--"}
        energy = f", E = {s['energy_int']:.3g}"
        ax[0].plot(tr["x"], tr["y"], label=label + energy, **style)
        d = np.min(
            np.hypot(tr["x"].to_numpy()[:, None] - discs[:, 0], tr["y"].to_numpy()[:, None] - discs[:, 1])
            - discs[:, 2],
            axis=1,
        )
        ax[1].plot(tr["t"], d, label=f"{label}: min {d.min():.3g} m", **style)
    for x, y, r in discs:
        ax[0].add_patch(_circle(x, y, r, fill=True, color="0.75"))
        ax[0].add_patch(_circle(x, y, r + margin, fill=False, color="0.4", linestyle=":"))
    ax[0].set_aspect("equal", adjustable="datalim")
    ax[0].set_xlabel("x [m]")
    ax[0].set_ylabel("y [m]")
    ax[0].set_title("paths of the axle midpoint", loc="left")
    ax[0].legend(loc="upper left", fontsize=7)
    ax[1].axhline(margin, color="0.4", linestyle=":", label=f"margin {margin:g} m")
    ax[1].axhline(0.0, color="0.6", linewidth=0.8)
    ax[1].set_xlabel("t [s]")
    ax[1].set_ylabel("clearance d(t) [m]")
    ax[1].set_title("clearance to the nearest disc", loc="left")
    ax[1].legend(loc="lower left", fontsize=7)
    caption(
        fig,
        "Fig. 3's problem with a disc of radius r (grey, the robot's footprint included) and the margin "
        "(dotted); d(t) = |(x, y)(t) - c| - r on the stored samples. Each method's plan re-simulated keeps "
        "d >= margin at every integrator step; E = 1/2 int u^T u dt.",
    )
    return save(fig, out_stem)


def _config(run_dir) -> dict:
    return yaml.safe_load((Path(run_dir) / "config.yaml").read_text())


def _circle(x, y, r, **style):
    from matplotlib.patches import Circle

    return Circle((x, y), r, **style)
