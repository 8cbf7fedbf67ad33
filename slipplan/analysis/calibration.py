"""Calibrating the paper's open values against Table 3's 0S rows.

``calibration_table`` turns the stored runs of conf/sweep/calibration.yaml into one
row per setting (k_s, c4, friction tail) and case (the sweep's experiments: Table 3's 0S rows),
with the four integrals and their ratios to the paper; ``choose_setting`` applies the criterion
of docs/results.md ("Calibrating the open values against Table 3") to it.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.analysis.paper import TABLE3
from slipplan.simulation.augmented import INTEGRAL_NAMES

SETTING = ["lateral_attenuation", "c4", "friction_tail"]
#: The criterion. Admissible: docs/model.md's physics, and the paper's own statement. The "zero" tail
#: transmits no force past the curve's zero, so a wheel spinning on a standing robot would not push
#: it (docs/model.md requires that it does); the "literal" tail pushes along the slip (not
#: dissipative); and the paper's runs used Eq. 4, i.e. c4 = 0.
ADMISSIBLE = {"friction_tail": "saturate", "c4": 0.0}
#: Among those: energy and motion within this of the paper in every row ...
HELD = {"energy_int": 0.03, "motion_int": 0.03}
#: ... and the smallest worst |log ratio| of the slip integral over these rows (2(a) cannot be fit:
#: no admissible setting brings it past ~0.6 of the paper's; see docs/results.md).
FITTED = ["table3_1a", "table3_1b", "table3_2b"]


def calibration_table(runs: pd.DataFrame) -> pd.DataFrame:
    """``runs``: one row per run with SETTING, experiment, status, converged and the four integrals."""
    out = runs[["experiment", *SETTING, "status", "converged", *INTEGRAL_NAMES]].copy()
    for i, key in enumerate(INTEGRAL_NAMES):
        out[f"{key}_ratio"] = [r[key] / TABLE3[r["experiment"]][i] for _, r in out.iterrows()]
    return out.sort_values([*SETTING, "experiment"], ignore_index=True)


def scores(table: pd.DataFrame) -> pd.DataFrame:
    """Per setting: whether it holds energy and motion, and the worst |log slip ratio| over FITTED."""
    rows, cases = [], sorted(table["experiment"].unique())
    for setting, group in table.groupby(SETTING, sort=True):
        by_case = group.set_index("experiment")
        complete = set(cases) <= set(by_case.index) and bool(by_case.loc[cases, "converged"].all())
        held = complete and all(
            (abs(by_case.loc[cases, f"{k}_ratio"] - 1) <= tol).all() for k, tol in HELD.items()
        )
        worst = float(np.max(np.abs(np.log(by_case.loc[FITTED, "slip_int_ratio"])))) if complete else np.inf
        rows.append({**dict(zip(SETTING, setting, strict=True)), "complete": complete, "held": held,
                     "worst_log_slip_ratio": worst})  # fmt: skip
    return pd.DataFrame(rows)


def choose_setting(table: pd.DataFrame) -> pd.Series:
    """The admissible, held setting with the smallest worst |log slip ratio| (ties: the smaller k_s)."""
    s = scores(table)
    admissible = (s["friction_tail"] == ADMISSIBLE["friction_tail"]) & (s["c4"] == ADMISSIBLE["c4"])
    return s[admissible & s["held"]].sort_values(["worst_log_slip_ratio", "lateral_attenuation"]).iloc[0]
