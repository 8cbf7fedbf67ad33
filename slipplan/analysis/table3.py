"""Our Table 3 rows beside the paper's (Table 3 of Zadarnowska 2016, values in slipplan.analysis.paper)."""

from __future__ import annotations

import numpy as np
import pandas as pd

from slipplan.analysis.paper import TABLE3
from slipplan.simulation.augmented import INTEGRAL_LABELS, INTEGRAL_NAMES

#: The integrals' labels in a Markdown cell (a bare | would split the cell).
LABELS = {key: label.replace("|", "\\|") for key, label in INTEGRAL_LABELS.items()}


#: The integral each secondary task minimises.
OBJECTIVE_INTEGRAL = {"energy": "energy_int", "slip": "slip_int"}


def comparison(summary: pd.DataFrame, alternatives: pd.DataFrame | None = None) -> pd.DataFrame:
    """One row per Table 3 run: status, iterations, error, ours, the paper's, ratio for each integral.

    With ``alternatives`` (runs of the same presets under the other stop rule and
    with planner.method=optimal), each 0S+1S row also gets the optimum of its
    objective in the same basis and the gaps (value - optimum) / optimum of the
    ECSA plan under each stop rule and of the paper's value.
    """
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
        if alternatives is not None and r["objective"] in OBJECTIVE_INTEGRAL:
            row.update(_gaps(name, r["objective"], pd.concat([summary, alternatives], ignore_index=True)))
        rows.append(row)
    return pd.DataFrame(rows)


def _gaps(name: str, objective: str, runs: pd.DataFrame) -> dict:
    """The optimum of ``name``'s objective and the gaps to it (NaN where a run is missing)."""
    key = OBJECTIVE_INTEGRAL[objective]
    mine = runs[runs["experiment"] == name]
    optimal = mine[mine["method"] == "optimal"]
    optimum = float(optimal.iloc[0][key]) if len(optimal) else np.nan
    out = {
        "objective_integral": key,
        "optimum": optimum,
        "optimum_status": optimal.iloc[0]["status"] if len(optimal) else "missing",
    }
    for rule in ("first", "secondary"):
        ecsa = mine[(mine["method"] == "ecsa") & (mine["stop_rule"] == rule)]
        value = float(ecsa.iloc[0][key]) if len(ecsa) else np.nan
        out[f"{key}_{rule}"] = value
        out[f"gap_{rule}"] = (value - optimum) / optimum
    paper = TABLE3[name][list(INTEGRAL_NAMES).index(key)]
    out["gap_paper"] = (paper - optimum) / optimum
    return out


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
    if "optimum" in table:
        lines += [
            "",
            _gap_markdown(table[table["optimum"].notna() | (table.get("optimum_status") == "missing")]),
        ]
    return "\n".join(lines) + "\n"


def _gap_markdown(rows: pd.DataFrame) -> str:
    """The optimality gap of each 0S+1S row: value (gap to the optimum) per plan."""
    head = [
        "run",
        "objective",
        "optimum (method=optimal)",
        "ECSA, stop_rule=first",
        "ECSA, secondary",
        "paper",
    ]
    lines = ["| " + " | ".join(head) + " |", "|" + "---|" * len(head)]
    for _, r in rows.iterrows():
        key = r["objective_integral"]
        paper = TABLE3[r["experiment"]][list(INTEGRAL_NAMES).index(key)]
        cells = [r["experiment"], LABELS[key], f"{_fmt(r['optimum'])} ({r['optimum_status']})"]
        for value, gap in ((r[f"{key}_first"], r["gap_first"]), (r[f"{key}_secondary"], r["gap_secondary"]),
                           (paper, r["gap_paper"])):  # fmt: skip
            cells.append(f"{_fmt(value)} ({gap:+.1%})" if np.isfinite(value) else "n/a")
        lines.append("| " + " | ".join(cells) + " |")
    return "\n".join(lines) + "\n"


def _fmt(v: float) -> str:
    return f"{v:.3g}" if abs(v) >= 1e-2 else f"{v:.3e}"
