"""Calibration figure: ratio to the paper of each integral and case against k_s."""

from __future__ import annotations

import pandas as pd

from slipplan.figures.style import INTEGRAL_MATH, caption, new_figure, save
from slipplan.simulation.augmented import INTEGRAL_NAMES

TAIL_STYLE = {"saturate": "-", "zero": "--", "literal": ":"}
C4_COLOR = {0.0: "tab:blue", 0.02: "tab:orange", 0.04: "tab:green"}


def calibration_figure(table: pd.DataFrame, out_stem) -> list[str]:
    """Rows: the four integrals; columns: the four 0S cases; one line per (tail, c4) against k_s."""
    cases = sorted(table["experiment"].unique())
    fig, ax = new_figure(len(INTEGRAL_NAMES), len(cases), width=14, height=11)
    fig.subplots_adjust(hspace=0.5, wspace=0.3, bottom=0.08)
    for i, key in enumerate(INTEGRAL_NAMES):
        for j, case in enumerate(cases):
            a = ax[len(cases) * i + j]
            rows = table[table["experiment"] == case]
            for (tail, c4), grp in rows.groupby(["friction_tail", "c4"], sort=True):
                grp = grp.sort_values("lateral_attenuation")
                ratio = grp[f"{key}_ratio"].where(grp["converged"])
                a.plot(grp["lateral_attenuation"], ratio, TAIL_STYLE[tail], marker="o", ms=3,
                       color=C4_COLOR.get(round(c4, 3), "k"), label=f"{tail}, $c_4$={c4:g}")  # fmt: skip
            a.axhline(1.0, color="k", lw=0.8)
            values = rows[f"{key}_ratio"].where(rows["converged"]).dropna()
            if len(values) and values.max() / values.min() > 20:  # runaway literal-tail plans
                a.set_yscale("log")
            a.set_title(f"{case}: {INTEGRAL_MATH[key]}", loc="left")
            a.set_xlabel("$k_s$")
            a.set_ylabel("ours / paper")
    ax[0].legend(ncol=1)
    text = (
        "Ratio to Table 3 of each integral, four 0S rows, against the lateral attenuation $k_s$; "
        "line style: friction tail, colour: $c_4$ of Eq. 5; missing points: the run did not converge."
    )
    caption(fig, text)
    return save(fig, out_stem)
