"""Print the tables that docs/results.md shows, from the stored results: ``python scripts/doc_tables.py``.

Run it after ``make reproduce`` (and ``snakemake --cores 2 study``); every number in those tables
comes from here.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd

from slipplan.analysis.paper import TABLE3
from slipplan.simulation.augmented import INTEGRAL_NAMES
from slipplan.tracking.controllers import CONTROLLERS, in_order, label


def cell(ours: float, paper: float | None) -> str:
    text = f"{ours:.3g}"
    return text if paper is None else f"{text} / {paper:.3g} (**{ours / paper:.2f}**)"


def paper_runs(summary: pd.DataFrame) -> str:
    head = "| run | surface | stop rule | status | iter. | ‖y(T) − y_d‖ | ½∫uᵀu | ∫‖Aẇ‖² | ∫vᵀv | ∫v̇ᵀv̇ |"
    lines = [head, "|" + "---|" * 10]
    order = {name: i for i, name in enumerate(["fig3", "fig4", "fig5", "fig6", *TABLE3])}
    for _, r in summary.sort_values("experiment", key=lambda c: c.map(order)).iterrows():
        paper = TABLE3.get(r["experiment"], (None,) * 4)
        values = [cell(r[k], p) for k, p in zip(INTEGRAL_NAMES, paper, strict=True)]
        head = [r["experiment"], r["surface"], r["stop_rule"], r["status"], str(r["iterations"])]
        lines.append("| " + " | ".join([*head, f"{r['final_error']:.2e}", *values]) + " |")
    return "\n".join(lines)


def tracking_headline(t: pd.DataFrame) -> str:
    """docs/tracking.md's table: terminal position error per controller (the registry's order and
    labels, one column each) and kind of mismatch; trial 1 (the later trials in their own lines)."""
    trials = t
    t = t[t["trial"] == 1] if "trial" in t else t
    controllers = in_order(t["controller"])
    clean = t[~t["noisy"]]
    own = clean["truth_surface"] == clean["plan_surface"]
    plannable = clean["plannable"].astype(bool) if "plannable" in clean else clean["status"] == "completed"
    surface = (~own) & plannable
    kinds = {
        "none": own & (clean["perturbation"] == "none"),
        "mass x0.9, x1.1": own & clean["perturbation"].isin(["mass x0.9", "mass x1.1"]),
        "mass x1.2": own & (clean["perturbation"] == "mass x1.2"),
        "k_s, c1, eps": own & clean["perturbation"].str.match(r"^(k_s|c1|eps)"),
        "other surface, plannable": surface,
        "other surface, not plannable": (~own) & ~plannable,
    }
    lines = ["| mismatch (no noise) | cells | " + " | ".join(label(c) for c in controllers) + " |"]
    lines.append("| --- | --- |" + " --- |" * len(controllers))
    for name, mask in kinds.items():
        sub = clean[mask]
        cols = []
        for c in controllers:
            e = sub[sub["controller"] == c]["position_error"]
            cols.append(f"{e.median():.2g} / {e.max():.2g}")
        lines.append(f"| {name} | {int(mask.sum() / len(controllers))} | " + " | ".join(cols) + " |")
    noisy = t[t["noisy"] & (t["perturbation"] == "none")]
    cols = [
        f"{noisy[noisy['controller'] == c]['position_error'].median():.2g} / "
        f"{noisy[noisy['controller'] == c]['position_error'].max():.2g}"
        for c in controllers
    ]
    lines.append(f"| none, pose noise | {len(noisy) // len(controllers)} | " + " | ".join(cols) + " |")
    counts = {}
    for c in ("learning", "nmpc", "adaptive_nmpc"):
        within = clean[surface & (clean["controller"] == c)]["position_error"]
        counts[c] = f"{int((within < 0.02).sum())} of {within.size}"
    zoh = t.drop_duplicates("plan_run_id")["left_hold_error"]
    wall = t[t["controller"] == "nmpc"]["step_wall_p95_ms"]
    return "\n".join(lines) + (
        f"\nwithin 2 cm on the plannable other-surface cells: {counts}"
        f"{learning_lines(trials)}"
        f"\nzero-order hold u(t_k), no feedback: {zoh.min():.3g}-{zoh.max():.3g} m"
        f"\nnmpc p95 wall per sample: median over runs {wall.median():.3g} ms, max {wall.max():.3g} ms"
        f"\nstatus: {t['status'].value_counts().to_dict()}"
    )


def learning_lines(t: pd.DataFrame) -> str:
    """The learning controller's lines: its plannable cells by trial (a cell whose trials stopped keeps
    its last one), its noisy cells and the wall time of its re-plans ("" without learning rows)."""
    if "trial" not in t or "replan_log" not in t:
        return ""
    learned = t[(t["controller"] == "learning") & t["plannable"].astype(bool)]
    by_trial = {}
    for _, rows in learned[~learned["noisy"]].groupby(["plan_run_id", "perturbation"]):
        ordered = rows.sort_values("trial")["position_error"].to_numpy()
        for n in (1, 2, 3):
            by_trial.setdefault(n, []).append(ordered[min(n, ordered.size) - 1])
    trials = {
        n: f"{sum(e < 1e-3 for e in v)} of {len(v)} within 1 mm, max {max(v):.2g}"
        for n, v in by_trial.items()
    }
    noisy = learned[learned["noisy"]]["position_error"]
    walls = [r["wall_s"] for log in t["replan_log"] for r in json.loads(log) if r["status"] != "kept"]
    out = f"\nlearning by trial (noise-free plannable): {trials}"
    if noisy.size:
        within = int((noisy < 0.03).sum())
        out += f"\nlearning, noisy plannable: {within} of {noisy.size} within 3 cm, max {noisy.max():.2g}"
    if walls:
        p95 = np.percentile(walls, 95)
        out += f"\nre-plans (replan_log): {len(walls)}, wall p95 {p95:.3g} s, max {max(walls):.3g} s"
    return out


def mujoco_table(t: pd.DataFrame) -> str:
    """docs/tracking.md's MuJoCo table: per paper plan, at its own surface's mu, the end error of open
    loop on slipplan's model (the reference's) and on MuJoCo, and of each controller (trial 1; the
    learning controller's last trial too) and the chassis' largest lift off the floor under open loop;
    then the median / largest over the cells at c1 x0.9, x1.1."""
    controllers = [c for c in in_order(t["controller"]) if c != "open_loop"]
    first = t[t["trial"] == 1]
    head = "| plan | μ | open loop, slipplan | open loop, MuJoCo | " + " | ".join(map(label, controllers))
    head += " | learning, last trial | lift, open loop |"
    lines = [head, "| --- |" + " --- |" * (len(controllers) + 5)]
    own = first[first["perturbation"] == "mujoco"]
    for experiment, rows in own.groupby("plan_experiment", sort=False):
        e = rows.set_index("controller")["position_error"]
        last = t[(t["perturbation"] == "mujoco") & (t["plan_experiment"] == experiment)]
        last = last[last["controller"] == "learning"].sort_values("trial").iloc[-1]
        cols = [f"{rows['plant_friction'].iloc[0]:.2f}", f"{rows['reference_error'].iloc[0]:.2g}"]
        cols += [f"{e['open_loop']:.2g}", *(f"{e[c]:.2g}" for c in controllers)]
        lift = f"{1e3 * rows.set_index('controller')['plant_lift']['open_loop']:.2g} mm"
        lines.append(f"| {experiment} | " + " | ".join(cols) + f" | {last['position_error']:.2g} | {lift} |")
    for name, sub in first[first["perturbation"] != "mujoco"].groupby("perturbation"):
        stats = sub.groupby("controller")["position_error"].agg(["median", "max"])
        lines.append(f"{name}: " + ", ".join(f"{c} {stats.loc[c, 'median']:.2g} / {stats.loc[c, 'max']:.2g}"
                                             for c in ["open_loop", *controllers]))  # fmt: skip
    return "\n".join(lines) + f"\nstatus: {t['status'].value_counts().to_dict()}"


AT_LIMIT = 0.999  # a sample with a wheel at this share of the limit or more is "at the limit"


def saturation_table(t: pd.DataFrame, trajectories: pd.DataFrame) -> str:
    """Per controller (first trials): the mean share of clipped samples and of samples at the limit,
    over all cells and over the plannable ones (docs/tracking.md, "Discs and the torque limit")."""
    u = trajectories[["u1", "u2"]].abs().max(axis=1)
    limit = t.set_index("run_id")["torque_limit"]
    at = (u >= AT_LIMIT * trajectories["run_id"].map(limit)).groupby(trajectories["run_id"]).mean()
    first = t[t["trial"] == 1].assign(at_limit=lambda d: d["run_id"].map(at))
    kinds = ("clipped", "at the limit")
    head = [f"{what}, {cells} cells" for what in kinds for cells in ("all", "plannable")]
    lines = ["| controller | " + " | ".join(head) + " |", "|" + " --- |" * (len(head) + 1)]
    names = [c for c in CONTROLLERS if c in set(first["controller"])]
    groups = [(f"`{c}`", first[first["controller"] == c]) for c in names] + [("all six", first)]
    for name, g in groups:
        plannable = g[g["plannable"]]
        shares = [g["saturated_share"], plannable["saturated_share"], g["at_limit"], plannable["at_limit"]]
        lines.append(f"| {name} | " + " | ".join(f"{100 * v.mean():.2g} %" for v in shares) + " |")
    return "\n".join(lines)


def main() -> None:
    results = Path("results")
    print(paper_runs(pd.read_parquet(results / "summary.parquet")))
    print()
    print((results / "table3.md").read_text().split("\n\n", 1)[1])
    robustness = pd.read_parquet(results / "robustness.parquet")
    mass = robustness[robustness["perturbation"].str.startswith("mass")]
    own = robustness[
        (robustness["perturbation"] == "none")
        & (robustness["executed_surface"] != robustness["plan_surface"])
    ]
    lo, hi = mass["position_error"].min(), mass["position_error"].max()
    print(f"mass +-10 %: position error {lo:.2f}-{hi:.2f} m")
    median, worst = own["position_error"].median(), own["position_error"].max()
    print(f"another surface: median {median:.2f} m, max {worst:.2f} m")
    tracking = results / "tracking.parquet"
    if tracking.exists():
        print(tracking_headline(pd.read_parquet(tracking)))
        torques = pd.read_parquet(results / "tracking/trajectories.parquet", columns=["run_id", "u1", "u2"])
        print(saturation_table(pd.read_parquet(tracking), torques))
    mujoco = results / "tracking_mujoco.parquet"
    if mujoco.exists():
        print(mujoco_table(pd.read_parquet(mujoco)))
    study = results / "study" / "summary.parquet"
    if study.exists():
        s = pd.read_parquet(study)
        print(s.groupby("method")["status"].value_counts().unstack(fill_value=0).to_string())


if __name__ == "__main__":
    main()
