"""The stored plans that ``slipplan-track`` drives, and the tables it writes (TRACKING_FILES).

A plan is a stored run directory (:mod:`slipplan.app.store`): its config.yaml and summary.parquet.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pandas as pd
from omegaconf import OmegaConf

from slipplan.app.config import to_run_spec
from slipplan.app.store import TRACKING_FILES, write_parquet

#: The tracking table's text columns.
STRINGS = (
    "run_id",
    "plan_run_id",
    "plan_experiment",
    "plan_surface",
    "perturbation",
    "truth_surface",
    "controller",
    "status",
    "hold",
    "message",
)


def load_plan(run_dir: Path):
    """(run spec, lambda, summary row) of a stored run directory."""
    spec = to_run_spec(OmegaConf.load(run_dir / "config.yaml"))
    summary = pd.read_parquet(run_dir / "summary.parquet").iloc[0]
    return spec, np.asarray(summary["lambda"], dtype=float), summary


def write_tracking(rows: list[dict], frames: list[pd.DataFrame], out: Path, meta: dict) -> None:
    """``out``/trajectories.parquet, then ``out``/tracking.parquet (which vouches for the first)."""
    out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows).astype(dict.fromkeys(STRINGS, "string"))
    traj = pd.concat(frames, ignore_index=True)
    write_parquet(traj, out / TRACKING_FILES[0], meta, vouched=True)
    write_parquet(table, out / TRACKING_FILES[1], meta, vouch_for=[out / TRACKING_FILES[0]])
