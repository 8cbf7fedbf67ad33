"""Our Table 3 rows beside the paper's (Table 3 of Zadarnowska 2016, values in slipplan.paper)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.paper import TABLE3
from slipplan.sensitivity import INTEGRAL_NAMES

LABELS = {
    "energy_int": "1/2 int u^T u",
    "slip_int": "int |A w_dot|^2",
    "motion_int": "int v^T v",
    "smooth_int": "int v_dot^T v_dot",
}


def comparison(summary: pd.DataFrame) -> pd.DataFrame:
    """One row per Table 3 run: status, iterations, error, ours, the paper's, ratio for each integral."""
    rows = []
    for name, paper_values in TABLE3.items():
        match = summary[summary["experiment"] == name]
        row = {"experiment": name}
        if match.empty:
            row["status"] = "missing"
            rows.append(row)
            continue
        r = match.iloc[0]
        row.update(
            status=r["status"],
            converged=bool(r["converged"]),
            stop_rule=r["stop_rule"],
            iterations=int(r["iterations"]),
            final_error=float(r["final_error"]),
            wall_s=float(r["wall_s"]),
        )
        for key, ref in zip(INTEGRAL_NAMES, paper_values, strict=True):
            row[key] = float(r[key])
            row[f"{key}_paper"] = ref
            row[f"{key}_ratio"] = float(r[key]) / ref
        rows.append(row)
    return pd.DataFrame(rows)


def to_markdown(table: pd.DataFrame) -> str:
    """The comparison as a Markdown table (a run that did not converge is marked)."""
    head = ["run", "stop rule", "status", "iter.", "final error", "wall [s]"]
    for key in INTEGRAL_NAMES:
        head.append(f"{LABELS[key]}: ours / paper (ratio)")
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in table.iterrows():
        if r.get("status") == "missing":
            lines.append(f"| {r['experiment']} | | missing |" + " |" * (len(head) - 3))
            continue
        mark = "" if r["converged"] else " **(not converged)**"
        cells = [
            r["experiment"],
            r["stop_rule"],
            r["status"] + mark,
            str(r["iterations"]),
            f"{r['final_error']:.2e}",
            f"{r['wall_s']:.2f}",
        ]
        for key in INTEGRAL_NAMES:
            ours, ref, ratio = r[key], r[f"{key}_paper"], r[f"{key}_ratio"]
            cells.append(f"{_fmt(ours)} / {_fmt(ref)} ({ratio:.2f})" if np.isfinite(ours) else "n/a")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fmt(v: float) -> str:
    return f"{v:.3g}" if abs(v) >= 1e-2 else f"{v:.3e}"
