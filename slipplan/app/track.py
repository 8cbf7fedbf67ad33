"""``slipplan-track``: closed-loop tracking of stored plans (one run, or a chunk of the mismatch matrix).

slipplan-track plan=results/runs/<run_id> controller=tvlqr truth.mass_factor=1.1
slipplan-track --matrix --chunk 0 --chunks 2 --out results/tracking/chunks/0 results/runs/<run_id> ...

The config is conf/track.yaml; the ``tracking`` and ``truth`` sections and the ``controller`` group
are registered from the core's dataclasses, so their defaults and allowed values live in one place.
A config error exits with code 2 and one line naming the dotted key.
"""

from __future__ import annotations

import argparse
import logging
import sys
from dataclasses import asdict, dataclass, fields
from pathlib import Path

import numpy as np
import pandas as pd
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.config import ConfigError, to_run_spec
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.truth import Mismatch
from slipplan.validation import require

log = logging.getLogger("slipplan.tracking")
TOP_KEYS = ("plan", "output_root", "tracking", "truth", "controller", "matrix")
MATRIX_KEYS = (
    "controllers",
    "surfaces",
    "mass_factor",
    "lateral_attenuation",
    "c1_factor",
    "contact_speed_eps",
    "position_noise",
    "heading_noise",
    "seeds",
)
TRACKING_FILES = ("trajectories.parquet", "tracking.parquet")  # tracking.parquet last: it vouches for both


def controller_settings(name: str):
    """The Settings dataclass of controller ``name``."""
    return CONTROLLERS[name].Settings


def register_track_configs() -> None:
    """The ``track_schema`` (tracking and truth sections) and one ``controller`` option per controller."""
    store = ConfigStore.instance()
    store.store(
        name="track_schema", node={"tracking": asdict(TrackingOptions()), "truth": asdict(Mismatch())}
    )
    for name in CONTROLLERS:
        store.store(group="controller", name=name, node={"name": name, **asdict(controller_settings(name)())})


@dataclass(frozen=True)
class TrackSpec:
    """One closed loop's config in the core's types."""

    plan: str
    controller: str
    settings: object  # the controller's Settings
    options: TrackingOptions
    mismatch: Mismatch
    output_root: str
    resolved: dict


def _section(d: dict, name: str, cls) -> object:
    data = d.get(name) or {}
    known = [f.name for f in fields(cls)]
    extra = [k for k in data if k not in known]
    from slipplan.app.workflow import did_you_mean

    require(
        not extra,
        f"{name}.{extra[0]}" if extra else name,
        f"no such setting{did_you_mean(extra[0], known) if extra else ''} (settings: {', '.join(known)})",
    )
    try:
        return cls(**data)
    except TypeError as err:
        raise ConfigError(f"{name}: {err}") from None


def resolved(cfg) -> dict:
    try:
        return OmegaConf.to_container(cfg, resolve=True)
    except OmegaConfBaseException as err:
        raise ConfigError(f"{getattr(err, 'full_key', '') or 'config'}: {err.msg}") from None


def to_track_spec(cfg) -> TrackSpec:
    """Validate the composed track config; :class:`ConfigError` names the dotted key."""
    d = resolved(cfg)
    extra = [k for k in d if k not in TOP_KEYS]
    require(not extra, extra[0] if extra else "", f"no such setting (settings: {', '.join(TOP_KEYS)})")
    controller = dict(d["controller"])
    name = controller.pop("name")
    require(name in CONTROLLERS, "controller.name", f"must be one of {tuple(CONTROLLERS)}, got {name!r}")
    settings = _section({"controller": controller}, "controller", controller_settings(name))
    options = _section(d, "tracking", TrackingOptions)
    mismatch = _section(d, "truth", Mismatch)
    matrix_of(d)  # the matrix section is checked too, so that a typo there fails here
    return TrackSpec(str(d["plan"]), name, settings, options, mismatch, str(d["output_root"]), d)


def matrix_of(d: dict):
    """The ``matrix`` section as :class:`slipplan.analysis.tracking.Matrix`."""
    from slipplan.analysis.tracking import Matrix
    from slipplan.model.surfaces import SURFACES

    m = dict(d.get("matrix") or {})
    extra = [k for k in m if k not in MATRIX_KEYS]
    require(
        not extra,
        f"matrix.{extra[0]}" if extra else "matrix",
        f"no such setting (settings: {', '.join(MATRIX_KEYS)})",
    )
    missing = [k for k in MATRIX_KEYS if k not in m]
    require(not missing, f"matrix.{missing[0]}" if missing else "matrix", "missing")
    for c in m["controllers"]:
        require(
            c in CONTROLLERS,
            "matrix.controllers",
            f"must name controllers of {tuple(CONTROLLERS)}, got {c!r}",
        )
    for s in m["surfaces"]:
        require(s in SURFACES, "matrix.surfaces", f"must name Table 2 surfaces {tuple(SURFACES)}, got {s!r}")
    for v in m["mass_factor"]:
        Mismatch(mass_factor=v)
    for v in m["c1_factor"]:
        Mismatch(c1_factor=v)
    for v in m["lateral_attenuation"]:
        Mismatch(lateral_attenuation=v)
    for v in m["contact_speed_eps"]:
        Mismatch(contact_speed_eps=v)
    for s in m["seeds"]:
        TrackingOptions(seed=s)
    TrackingOptions(position_noise=m["position_noise"], heading_noise=m["heading_noise"])
    as_tuple = {k: tuple(m[k]) for k in MATRIX_KEYS if isinstance(m[k], list)}
    return Matrix(**{**m, **as_tuple})


def compose_track(overrides: list[str]):
    """conf/track.yaml with ``overrides`` (the compose API, as ``slipplan-track`` sees it)."""
    from hydra import compose

    from slipplan.app.workflow import _initialize

    _initialize()
    register_track_configs()
    return compose(config_name="track", overrides=list(overrides))


def load_plan(run_dir: Path):
    """(run spec, lambda, summary row) of a stored run directory."""
    spec = to_run_spec(OmegaConf.load(run_dir / "config.yaml"))
    summary = pd.read_parquet(run_dir / "summary.parquet").iloc[0]
    return spec, np.asarray(summary["lambda"], dtype=float), summary


def _plan_columns(summary) -> dict:
    return {
        "plan_run_id": summary["run_id"],
        "plan_experiment": summary["experiment"],
        "plan_surface": summary["surface"],
        "plan_final_error": float(summary["final_error"]),
    }


def track_plan(run_dir: Path, matrix, options: TrackingOptions, settings: dict, cells=None):
    """The rows and trajectories of every cell of the matrix on one stored plan."""
    from slipplan.analysis.tracking import build_controllers, cell_rows, mismatches, noise_options
    from slipplan.tracking.reference import held_error, sample_plan

    spec, lam, summary = load_plan(run_dir)
    reference = sample_plan(
        spec.problem,
        lam,
        options.sample_period,
        options.hold,
        tol=spec.options.tol,
        options=spec.options.simulation,
    )
    factories = build_controllers(reference, settings)
    left_error = held_error(spec.problem, lam, options.sample_period, "left", spec.options.simulation)
    plan_cols = {
        **_plan_columns(summary),
        "sample_period": options.sample_period,
        "hold": options.hold,
        "reference_error": reference.terminal_error,
        "left_hold_error": left_error,
    }
    rows, frames = [], []
    grid = cells or [
        (m, o) for m in mismatches(matrix, summary["surface"]) for o in noise_options(matrix, options)
    ]
    for mismatch, opts in grid:
        cell, loops = cell_rows(reference, mismatch, opts, factories)
        for row, (name, loop) in zip(cell, loops, strict=True):
            row.update(plan_cols)
            row["run_id"] = f"{summary['run_id']}|{row['perturbation']}|{row['seed']}|{name}"
            rows.append(row)
            if loop is not None:  # None: a controller not driven on an unreachable cell
                frames.append(
                    trajectory_frame(row["run_id"], reference, loop, spec.problem.model.robot.half_axle)
                )
        log.info(
            "%s, %s, seed %d: %s",
            summary["experiment"],
            mismatch.label(),
            opts.seed,
            ", ".join(f"{r['controller']} {r['position_error']:.2e} m" for r in cell),
        )
    return rows, frames


def trajectory_frame(run_id: str, reference, loop, half_axle: float) -> pd.DataFrame:
    """One closed loop at its samples: the true pose, the reference pose and the applied torques."""
    n = loop.t.size
    u = np.full((n, 2), np.nan)
    u[: n - 1] = loop.u
    return pd.DataFrame(
        {
            "run_id": pd.array([run_id] * n, dtype="string"),
            "k": np.arange(n),
            "t": loop.t,
            "x": loop.x[:, 0],
            "y": loop.x[:, 1],
            "theta": loop.x[:, 2] / half_axle,
            "x_ref": reference.x[:n, 0],
            "y_ref": reference.x[:n, 1],
            "theta_ref": reference.x[:n, 2] / half_axle,
            "u1": u[:, 0],
            "u2": u[:, 1],
        }
    )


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


def write_tracking(rows: list[dict], frames: list[pd.DataFrame], out: Path, meta: dict) -> None:
    """``out``/trajectories.parquet, then ``out``/tracking.parquet (which vouches for the first)."""
    from slipplan.app.store import write_parquet

    out.mkdir(parents=True, exist_ok=True)
    table = pd.DataFrame(rows).astype(dict.fromkeys(STRINGS, "string"))
    traj = pd.concat(frames, ignore_index=True)
    write_parquet(traj, out / TRACKING_FILES[0], meta, vouched=True)
    write_parquet(table, out / TRACKING_FILES[1], meta, vouch_for=[out / TRACKING_FILES[0]])


def _exit_config(err: Exception) -> None:
    print(f"slipplan-track: invalid config: {err}", file=sys.stderr)
    sys.exit(2)


def _spec_or_exit(overrides: list[str]) -> TrackSpec:
    from hydra.errors import HydraException

    from slipplan.app.workflow import composition_error, did_you_mean

    try:
        return to_track_spec(compose_track(overrides))
    except ConfigError as err:
        _exit_config(err)
    except (HydraException, OmegaConfBaseException, ValueError) as err:
        message = composition_error(overrides, err)
        key = message.split(":")[0]
        if message.endswith(": no such setting") and "." in key:
            section, _, name = key.rpartition(".")
            known = track_keys(section, overrides)
            message += f"{did_you_mean(name, known)} (settings: {', '.join(known)})"
        _exit_config(message)


def track_keys(section: str, overrides: list[str]) -> list[str]:
    """The settings of a section of the track config (``controller``: of the chosen controller)."""
    if section == "controller":
        chosen = [o.split("=", 1)[1] for o in overrides if o.startswith("controller=")]
        name = chosen[-1] if chosen and chosen[-1] in CONTROLLERS else compose_track([]).controller.name
        return [f.name for f in fields(controller_settings(name))]
    return {
        "tracking": [f.name for f in fields(TrackingOptions)],
        "truth": [f.name for f in fields(Mismatch)],
        "matrix": list(MATRIX_KEYS),
    }.get(section, [])


def main(argv: list[str] | None = None) -> None:
    ap = argparse.ArgumentParser(
        prog="slipplan-track", description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "overrides",
        nargs="*",
        help="key=value overrides of conf/track.yaml (one run), "
        "or the run directories of the plans (--matrix)",
    )
    ap.add_argument("--cfg", action="store_true", help="print the composed config and exit")
    ap.add_argument("--matrix", action="store_true", help="run the mismatch matrix on the given plans")
    ap.add_argument("--chunk", type=int, default=0)
    ap.add_argument("--chunks", type=int, default=1)
    ap.add_argument("--out", help="--matrix: the chunk's directory")
    ap.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="--matrix: an override of conf/track.yaml (repeatable)",
    )
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)
    if args.matrix:
        if args.out is None:
            ap.error("--matrix needs --out, the chunk's directory")
        if not 0 <= args.chunk < args.chunks:
            ap.error(f"--chunk must be in [0, --chunks), got --chunk {args.chunk} --chunks {args.chunks}")
        return _matrix(args)
    if args.cfg:
        print(OmegaConf.to_yaml(compose_track(args.overrides)))
        return None
    spec = _spec_or_exit(args.overrides)
    if spec.plan in ("???", "None"):
        _exit_config(ConfigError("plan: give a stored run directory, plan=results/runs/<run_id>"))
    _one(spec)
    return None


def _settings_of(spec: TrackSpec, names) -> dict:
    """Each named controller's default settings, the spec's own for its controller."""
    return {n: spec.settings if n == spec.controller else controller_settings(n)() for n in names}


def _one(spec: TrackSpec) -> None:
    from slipplan.app.store import provenance

    run_dir = Path(spec.plan)
    if not (run_dir / "summary.parquet").is_file():
        _exit_config(ConfigError(f"plan: {run_dir} is not a stored run (no summary.parquet)"))
    names = ["open_loop", spec.controller] if spec.controller != "open_loop" else ["open_loop"]
    try:
        rows, frames = track_plan(
            run_dir, None, spec.options, _settings_of(spec, names), cells=[(spec.mismatch, spec.options)]
        )
    except ConfigError as err:  # a value that does not fit the plan (a sample period that does not divide T)
        _exit_config(err)
    rows, frames = rows[-1:], frames[-1:]
    out = Path(spec.output_root)
    write_tracking(rows, frames, out, provenance(spec.resolved))
    r = rows[0]
    print(
        f"slipplan-track: {r['controller']} on {r['perturbation']}: {r['status']}, ends "
        f"{r['position_error']:.3g} m and {r['heading_error']:.3g} rad from the target "
        f"(open loop: {r['open_loop_position_error']:.3g} m); "
        f"controller p95 {r['step_wall_p95_ms']:.3g} ms per sample -> {out}/tracking.parquet"
    )


def _matrix(args) -> None:
    from slipplan.app.store import provenance

    spec = _spec_or_exit(args.set)
    matrix = matrix_of(spec.resolved)
    plans = sorted(args.overrides, key=lambda d: Path(d).name)
    mine = plans[args.chunk :: args.chunks]
    rows, frames = [], []
    for run_dir in mine:
        r, f = track_plan(Path(run_dir), matrix, spec.options, _settings_of(spec, matrix.controllers))
        rows += r
        frames += f
    meta = provenance({**spec.resolved, "plans": mine})
    write_tracking(rows, frames, Path(args.out), meta)
    print(f"slipplan-track: {len(rows)} closed loops of {len(mine)} plans -> {args.out}", file=sys.stderr)
