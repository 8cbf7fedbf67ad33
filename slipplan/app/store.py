"""Parquet results with provenance, written atomically (the run/IO layer).

Per run, ``<root>/<run_id>/``: trajectory.parquet, iterations.parquet,
summary.parquet (one row) and the resolved config.yaml; per chunk of a sweep, CHUNK_FILES; per
chunk of the tracking matrix, TRACKING_FILES (written by :mod:`slipplan.app.tracking_store`).
Every Parquet file carries ``slipplan`` provenance JSON in its schema metadata.
"""

from __future__ import annotations

import datetime as dt
import functools
import importlib.metadata as md
import json
import platform
import subprocess
from pathlib import Path

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from slipplan.app.atomic import write_atomic
from slipplan.app.integrity import PROVENANCE_KEY, content_digest, damage, digests
from slipplan.model.dynamics import MODES as WHEEL_MODES
from slipplan.planning.objectives import constraint_tasks
from slipplan.planning.problem import PlanResult
from slipplan.simulation.augmented import INTEGRAL_NAMES
from slipplan.simulation.blas import kernels

PACKAGES = (
    "slipplan",
    "numpy",
    "scipy",
    "numba",
    "pandas",
    "pyarrow",
    "hydra-core",
    "omegaconf",
    "matplotlib",
)
MODES = pd.CategoricalDtype(list(WHEEL_MODES))
TRAJECTORY_COLUMNS = (
    "run_id t x y theta phi1 phi2 dx dy dtheta dphi1 dphi2 u1 u2 s_L1 s_L2 s_S1 s_S2 mode1 mode2 v "
    "energy_cum slip_cum".split()
)
ITERATION_COLUMNS = (
    "run_id k error_norm secondary_value step_norm cond_G n_steps wall_s accepted damping optimality".split()
)


def git_commit() -> str:
    """HEAD of the checkout this package lives in, '+dirty' if it has changes; 'unknown' outside git."""
    repo = Path(__file__).resolve().parents[2]
    try:
        head = subprocess.run(
            ["git", "rev-parse", "HEAD"], cwd=repo, capture_output=True, text=True, check=True
        )
        dirty = subprocess.run(
            ["git", "status", "--porcelain", "--", "slipplan", "conf"],
            cwd=repo,
            capture_output=True,
            text=True,
            check=True,
        )
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head.stdout.strip() + ("+dirty" if dirty.stdout.strip() else "")


@functools.cache
def environment() -> dict:
    """What every file a process writes shares: code, packages, Python, machine, BLAS kernels (once)."""
    versions = {}
    for name in PACKAGES:
        try:
            versions[name] = md.version(name)
        except md.PackageNotFoundError:
            versions[name] = "not installed"
    return {
        "slipplan_version": versions["slipplan"],
        "git_commit": git_commit(),
        "packages": versions,
        "python": platform.python_version(),
        "machine": platform.machine(),
        "blas": kernels(),
    }


def provenance(resolved: dict) -> dict:
    """The provenance of a file: the resolved config it came from, the environment, when (UTC)."""
    created = dt.datetime.now(dt.UTC).isoformat(timespec="seconds")  # a record only, never read back
    return {"config": resolved, **environment(), "created": created}


def write_parquet(df: pd.DataFrame, path: Path, meta: dict, vouch_for=(), vouched: bool = False) -> None:
    """Write ``df`` with ``meta`` in the schema metadata, with page checksums; temporary file, then rename.

    ``vouch_for``: files written before this one, whose SHA-256 digests go into ``meta["files"]``;
    unless ``vouched`` (a later file will record this one's digest), the digest of its own values
    goes into ``meta["content_sha256"]`` (:mod:`slipplan.app.integrity`).
    """
    meta = {**meta, "files": digests(vouch_for)} if vouch_for else meta
    table = pa.Table.from_pandas(df, preserve_index=False)
    meta = meta if vouched else {**meta, "content_sha256": content_digest(table, meta)}
    table = table.replace_schema_metadata({**(table.schema.metadata or {}), PROVENANCE_KEY: json.dumps(meta)})
    write_atomic(path, lambda tmp: pq.write_table(table, tmp, write_page_checksum=True))


def trajectory_frame(run_id: str, result: PlanResult, half_axle: float, wheel_radius: float) -> pd.DataFrame:
    """The final plan's trajectory in the paper's original coordinates (theta, phi_i in rad)."""
    return trajectories([(run_id, result, half_axle, wheel_radius)])


def trajectories(runs: list) -> pd.DataFrame:
    """The trajectories of (run_id, result, half axle l, wheel radius r) tuples, one after the other."""
    parts = [_trajectory_columns(*run) for run in runs]
    cols = {name: np.concatenate([part[name] for part in parts]) for name in TRAJECTORY_COLUMNS}
    frame = pd.DataFrame(cols)
    frame["run_id"] = frame["run_id"].astype("string")
    for mode in ("mode1", "mode2"):
        frame[mode] = pd.Categorical(frame[mode], dtype=MODES)
    return frame


def _trajectory_columns(run_id: str, result: PlanResult, half_axle: float, wheel_radius: float) -> dict:
    tr = result.trajectory
    x, n = tr.x, tr.t.size
    modes = np.asarray(WHEEL_MODES)[tr.driving.astype(int)]  # False: braking, True: driving
    return {
        "run_id": np.full(n, run_id, dtype=object),
        "t": tr.t,
        "x": x[:, 0],
        "y": x[:, 1],
        "theta": x[:, 2] / half_axle,
        "phi1": x[:, 3] / wheel_radius,
        "phi2": x[:, 4] / wheel_radius,
        "dx": x[:, 5],
        "dy": x[:, 6],
        "dtheta": x[:, 7] / half_axle,
        "dphi1": x[:, 8] / wheel_radius,
        "dphi2": x[:, 9] / wheel_radius,
        "u1": tr.u[:, 0],
        "u2": tr.u[:, 1],
        "s_L1": tr.s_long[:, 0],
        "s_L2": tr.s_long[:, 1],
        "s_S1": tr.s_lat[:, 0],
        "s_S2": tr.s_lat[:, 1],
        "mode1": modes[:, 0],
        "mode2": modes[:, 1],
        "v": np.hypot(x[:, 5], x[:, 6]),
        "energy_cum": tr.running_integrals[:, INTEGRAL_NAMES.index("energy_int")],
        "slip_cum": tr.running_integrals[:, INTEGRAL_NAMES.index("slip_int")],
    }


def iterations_frame(run_id: str, result: PlanResult) -> pd.DataFrame:
    """One row per simulation of the run (:class:`~slipplan.planning.problem.Iteration`)."""
    return iterations([(run_id, result)])


def iterations(runs: list) -> pd.DataFrame:
    """The iterations of (run_id, result) pairs, one after the other."""
    rows = [{"run_id": run_id, **vars(it)} for run_id, result in runs for it in result.log]
    frame = pd.DataFrame(rows, columns=ITERATION_COLUMNS)
    return frame.astype({"run_id": "string", "k": "int64", "n_steps": "int64", "accepted": "bool"})


#: The summary's text columns (every other column is a number, a flag or a list of numbers).
SUMMARY_STRINGS = (
    "run_id experiment surface scenario objective method stop_rule friction_tail status secondary_status "
    "message warm_start".split()
)


def summary_frame(spec, result: PlanResult) -> pd.DataFrame:
    """One row: what was asked, what came out, the four integrals of Table 3."""
    return summaries([(spec, result)])


def summaries(runs: list) -> pd.DataFrame:
    """One summary row per (spec, result) pair."""
    rows = [{**_asked(spec), **_outcome(result)} for spec, result in runs]
    return pd.DataFrame(rows).astype(dict.fromkeys(SUMMARY_STRINGS, "string"))


def _asked(spec) -> dict:
    """The run's settings, as the summary stores them."""
    p, o = spec.problem, spec.options
    return {
        "run_id": spec.run_id,
        "experiment": spec.experiment,
        "surface": spec.surface,
        "scenario": spec.scenario,
        "objective": spec.objective,
        "method": o.method,
        "stop_rule": o.stop_rule,
        "lateral_attenuation": p.model.lateral_attenuation,
        "c4": p.model.c4,
        "friction_tail": p.model.friction_tail,
        "fourier_order": p.basis.order,
        "decay0": float(o.decay[0]),
        "decay1": float(o.decay[1]),
        "tol": o.tol,
        "margin": next((t.margin for t in constraint_tasks(p.task) if t.name == "obstacles"), np.nan),
        "T": p.basis.horizon,
        "x0": [float(v) for v in p.x0],
        "y_target": [float(v) for v in p.target],
        "lambda0": [float(v) for v in p.lambda0],
    }


def _outcome(result: PlanResult) -> dict:
    """What the run returned: the plan, its status and error, and its trajectory's integrals."""
    tr = result.trajectory
    integrals = tr.integrals if tr.success else dict.fromkeys(INTEGRAL_NAMES, np.nan)
    return {
        "lambda": [float(v) for v in result.lam],
        "y_final": [float(v) for v in result.y_final],
        "status": result.status.name,
        "secondary_status": result.secondary_status.name if result.secondary_status else "none",
        "message": result.message,
        "converged": result.converged,
        "iterations": result.iterations,
        "final_error": result.final_error,
        "iterate_error": result.iterate_error,
        **{k: float(integrals[k]) for k in INTEGRAL_NAMES},
        "n_switches": len(tr.switches),
        "n_fallbacks": result.n_fallbacks,
        "max_simulation_s": result.max_simulation_s,
        "warm_start": result.warm_start,
        "optimality": result.optimality,
        "peak_torque": result.peak_torque,
        "min_clearance": result.min_clearance,
        "wall_s": result.wall_s,
    }


def write_run(spec, result: PlanResult, root: Path) -> Path:
    """Write a run's four files into ``root/run_id``; the summary last, vouching for the other three."""
    out = Path(root) / spec.run_id
    meta = provenance(spec.resolved)
    robot = spec.problem.model.robot
    trajectory = trajectory_frame(spec.run_id, result, robot.half_axle, robot.wheel_radius)
    write_parquet(trajectory, out / "trajectory.parquet", meta, vouched=True)
    write_parquet(iterations_frame(spec.run_id, result), out / "iterations.parquet", meta, vouched=True)
    write_atomic(out / "config.yaml", lambda tmp: Path(tmp).write_text(_yaml(spec.resolved)))
    others = [out / name for name in RUN_FILES[:-1]]
    write_parquet(summary_frame(spec, result), out / "summary.parquet", meta, vouch_for=others)
    return out


RUN_FILES = ("trajectory.parquet", "iterations.parquet", "config.yaml", "summary.parquet")  # summary last
#: A chunk of a sweep stored as one table per kind, every row carrying its run_id (summary last).
CHUNK_FILES = ("trajectory.parquet", "iterations.parquet", "configs.parquet", "summary.parquet")
#: A chunk of the tracking matrix (tracking_store.py); tracking.parquet last: it vouches for both.
TRACKING_FILES = ("trajectories.parquet", "tracking.parquet")


def write_chunk(runs: list, out: Path, meta: dict) -> Path:
    """Write a chunk's (spec, result) pairs into ``out`` as CHUNK_FILES, the summary vouching for the rest."""
    out = Path(out)
    configs = [
        pd.DataFrame(
            {"run_id": [s.run_id for s, _ in runs], "config": [json.dumps(s.resolved) for s, _ in runs]}
        )
    ]
    tables = {
        "trajectory.parquet": trajectories([(s.run_id, r, *_scales(s)) for s, r in runs]),
        "iterations.parquet": iterations([(s.run_id, r) for s, r in runs]),
        "configs.parquet": _concat(configs),
    }
    for name, frame in tables.items():
        write_parquet(frame, out / name, meta, vouched=True)
    summary = summaries(runs)
    write_parquet(summary, out / "summary.parquet", meta, vouch_for=[out / n for n in CHUNK_FILES[:-1]])
    return out


def _scales(spec) -> tuple[float, float]:
    robot = spec.problem.model.robot
    return robot.half_axle, robot.wheel_radius


def _concat(frames: list[pd.DataFrame]) -> pd.DataFrame:
    frame = pd.concat(frames, ignore_index=True)
    return frame.astype({"run_id": "string"})


def stored_run_is_complete(out: Path) -> bool:
    """True if the run in ``out`` has all its files and each is what its summary recorded."""
    return not damage(Path(out) / "summary.parquet")


def _yaml(data: dict) -> str:
    """Plain data as YAML (libyaml's dumper where PyYAML has it: the config of every run is written)."""
    import yaml

    return yaml.dump(data, Dumper=getattr(yaml, "CSafeDumper", yaml.SafeDumper), sort_keys=False)
