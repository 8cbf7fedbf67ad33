"""``slipplan-track``: closed-loop tracking of stored plans (one run, or a chunk of the mismatch matrix).

slipplan-track plan=results/runs/<run_id> controller=tvlqr truth.mass_factor=1.1
slipplan-track --matrix --chunk 0 --chunks 2 --out results/tracking/chunks/0 results/runs/<run_id> ...

The config is conf/track.yaml (:mod:`slipplan.app.track_config`); the closed loops are driven by
:func:`slipplan.analysis.tracking.track_plan` and stored by :mod:`slipplan.app.tracking_store`.
A config error exits with code 2 and one line naming the dotted key.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from hydra.errors import HydraException
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.config import ConfigError
from slipplan.app.errors import composition_error, did_you_mean
from slipplan.app.track_config import TrackSpec, compose_track, matrix_of, to_track_spec, track_keys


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


def _one(spec: TrackSpec) -> None:
    from slipplan.analysis.tracking import track_plan
    from slipplan.app.store import provenance
    from slipplan.app.tracking_store import load_plan, write_tracking

    run_dir = Path(spec.plan)
    if not (run_dir / "summary.parquet").is_file():
        _exit_config(ConfigError(f"plan: {run_dir} is not a stored run (no summary.parquet)"))
    names = ["open_loop", spec.controller] if spec.controller != "open_loop" else ["open_loop"]
    try:
        rows, frames = track_plan(
            *load_plan(run_dir),
            None,
            spec.options,
            spec.settings_of(names),
            cells=[(spec.mismatch, spec.options)],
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
    from slipplan.analysis.tracking import track_plan
    from slipplan.app.store import provenance
    from slipplan.app.tracking_store import load_plan, write_tracking

    spec = _spec_or_exit(args.set)
    matrix = matrix_of(spec.resolved)
    plans = sorted(args.overrides, key=lambda d: Path(d).name)
    mine = plans[args.chunk :: args.chunks]
    rows, frames = [], []
    for run_dir in mine:
        r, f = track_plan(
            *load_plan(Path(run_dir)), matrix, spec.options, spec.settings_of(matrix.controllers)
        )
        rows += r
        frames += f
    meta = provenance({**spec.resolved, "plans": mine})
    write_tracking(rows, frames, Path(args.out), meta)
    print(f"slipplan-track: {len(rows)} closed loops of {len(mine)} plans -> {args.out}", file=sys.stderr)


def _spec_or_exit(overrides: list[str]) -> TrackSpec:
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


def _exit_config(err: Exception) -> None:
    print(f"slipplan-track: invalid config: {err}", file=sys.stderr)
    sys.exit(2)
