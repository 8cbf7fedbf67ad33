"""The ``slipplan-track`` command: one closed loop of a stored plan, or a chunk of the mismatch matrix.

The config is conf/track.yaml (:mod:`slipplan.app.track_config`); the plan is found and read by
:mod:`slipplan.app.tracking_store`, the closed loops are driven by
:func:`slipplan.analysis.tracking.track_plan`.  Every error ends in one line on stderr: a config
error (the dotted key, the plan) with exit code 2, a file that cannot be written with exit code 1.
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

from omegaconf import OmegaConf

from slipplan.app import console
from slipplan.app.config import ConfigError
from slipplan.app.track_config import TrackSpec, composed_track, to_track_spec

CONFIG_ERROR_EXIT, IO_ERROR_EXIT = 2, 1
HELP = """\
Drive a stored plan in closed loop: a controller follows the plan on a "true" robot and surface
that differ from the model the plan was made on, and the command prints how far from the target
it ends. Settings are key=value pairs (see them all with --cfg).

examples:
  slipplan-track plan=fig3 controller=tvlqr truth.mass_factor=1.1
  slipplan-track plan=results/runs/<run_id> controller=nmpc truth.surface=snow

plan= is an experiment of conf/experiment/ (its paper run, stored under results/runs/ by
snakemake --cores 2) or the directory of a stored run. Each closed loop is written to its own
directory, results/tracking/single/<plan run id>-<controller>-<hash of its settings>/
(tracking.parquet and trajectories.parquet); the last line printed names it.
--matrix runs the mismatch matrix on the given plans (this is what snakemake --cores 2 tracking
calls). A bad setting exits with code 2, a directory that cannot be written with code 1."""


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # one line, not the usage block
        _exit(f"{message} (see slipplan-track --help)", CONFIG_ERROR_EXIT)


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="slipplan-track", description=HELP, formatter_class=argparse.RawDescriptionHelpFormatter
    )
    ap.add_argument(
        "overrides",
        nargs="*",
        help="key=value settings (one closed loop), or the plans (--matrix: experiments or run directories)",
    )
    ap.add_argument("--cfg", action="store_true", help="print the settings with their values and exit")
    ap.add_argument("--matrix", action="store_true", help="run the mismatch matrix on the given plans")
    ap.add_argument(
        "--chunk", type=int, default=0, help="--matrix: which block of the (plan, cell) list to run (0, 1...)"
    )
    ap.add_argument("--chunks", type=int, default=1, help="--matrix: in how many blocks the list is split")
    ap.add_argument("--out", help="--matrix: the directory of this block's tables")
    ap.add_argument(
        "--set", action="append", default=[], metavar="KEY=VALUE", help="--matrix: a setting (repeatable)"
    )
    return ap


def main(argv: list[str] | None = None) -> None:
    ap = _parser()
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="%(message)s", stream=sys.stdout)
    # on the console: the matrix's line per cell (its progress) and every warning; not the planner's
    # iterations (of the re-plans and plannability runs), and for one closed loop its one line only
    console.keep_on_console(lambda record: args.matrix and record.name == "slipplan.tracking")
    if args.matrix:
        if args.out is None or not args.out.strip():
            ap.error("--matrix needs --out, the chunk's directory")
        if not 0 <= args.chunk < args.chunks:
            ap.error(f"--chunk must be in [0, --chunks), got --chunk {args.chunk} --chunks {args.chunks}")
        if not args.overrides:
            ap.error("--matrix needs the plans (experiments or stored run directories)")
        return _matrix(args)
    given = [f"--{k}" for k in ("chunk", "chunks", "out", "set") if getattr(args, k) != ap.get_default(k)]
    if given:
        ap.error(f"{given[0]} goes with --matrix; one closed loop takes key=value settings only")
    if args.cfg:
        print(OmegaConf.to_yaml(_composed_or_exit(args.overrides)))
        return None
    spec = _spec_or_exit(args.overrides)
    _one(spec)
    return None


def _plan_or_exit(value):
    """(run directory, (run spec, lambda, summary row)) of the ``plan`` value, or exit 2."""
    from slipplan.app.tracking_store import find_plan, load_plan

    try:
        run_dir = find_plan(value)
        return run_dir, load_plan(run_dir)
    except ConfigError as err:
        _exit_config(err)


def _one(spec: TrackSpec) -> None:
    from slipplan.analysis.tracking import track_plan
    from slipplan.app.store import provenance
    from slipplan.app.track_matrix import plannability
    from slipplan.app.tracking_store import write_tracking

    run_dir, stored = _plan_or_exit(spec.resolved["plan"])
    out = Path(spec.output_root) / spec.loop_id(stored[2]["run_id"])
    _writable_or_exit(out, "output_root")
    _cache_writable_or_exit(spec)
    names = ["open_loop", spec.controller] if spec.controller != "open_loop" else ["open_loop"]
    cells = [(spec.mismatch, spec.options)]
    try:
        rows, frames = track_plan(
            *stored,
            None,
            spec.options,
            spec.settings_of(names),
            cells,
            plannability(spec.plannable_cache),
            spec.plant,
        )
    except ConfigError as err:  # a value that does not fit the plan (a sample period that does not divide T)
        _exit_config(err)
    mine = [i for i, row in enumerate(rows) if row["controller"] == spec.controller]  # each of its trials
    rows, frames = [rows[i] for i in mine], [frames[i] for i in mine]
    try:
        write_tracking(rows, frames, out, provenance({**spec.resolved, "plan": str(run_dir)}))
    except OSError as err:
        _exit(f"output_root: cannot write {out}: {err.strerror or err}", IO_ERROR_EXIT)
    r = rows[-1]
    noise = f"seed {r['seed']}" if r["noisy"] else "no noise"
    trial = f", trial {r['trial']}" if len(rows) > 1 else ""  # the last one driven
    print(
        f"slipplan-track: {r['controller']} on {r['perturbation']} ({noise}{trial}): {r['status']}, ends "
        f"{r['position_error']:.3g} m and {r['heading_error']:.3g} rad from the target "
        f"(open loop: {r['open_loop_position_error']:.3g} m); "
        f"controller p95 {r['step_wall_p95_ms']:.3g} ms per sample -> {out}/tracking.parquet"
    )


def _matrix(args) -> None:
    from slipplan.app.store import provenance
    from slipplan.app.track_matrix import chunk_cells, plannability, track_block
    from slipplan.app.tracking_store import write_tracking

    spec, matrix = _matrix_spec_or_exit(args.set)
    plans = sorted(args.overrides, key=lambda d: Path(d).name)
    stored = [_plan_or_exit(value) for value in plans]  # every plan is checked before any is driven
    loaded = [plan for _, plan in stored]
    mine = chunk_cells([p[2]["surface"] for p in loaded], matrix, spec.options, args.chunk, args.chunks)
    if not mine:
        _exit_config(f"--chunk {args.chunk}: the matrix has fewer (plan, cell) pairs than {args.chunks}")
    out = Path(args.out)
    _writable_or_exit(out, "--out")
    _cache_writable_or_exit(spec)
    settings, memo = spec.settings_of(matrix.controllers), plannability(spec.plannable_cache)
    try:  # chunk k of n: the k-th contiguous block of the (plan, cell) list (slipplan.app.track_matrix)
        rows, frames = track_block(loaded, mine, matrix, spec.options, settings, memo, spec.plant)
    except ConfigError as err:
        _exit_config(err)
    meta = provenance({**spec.resolved, "plans": [str(stored[i][0]) for i, _ in mine]})
    try:
        write_tracking(rows, frames, out, meta)
    except OSError as err:
        _exit(f"--out: cannot write {out}: {err.strerror or err}", IO_ERROR_EXIT)
    print(f"slipplan-track: {len(rows)} closed loops of {len(mine)} plans -> {out}", file=sys.stderr)


def _writable_or_exit(out: Path, key: str) -> None:
    """Create ``out`` before any closed loop runs, or exit 1 naming ``key``."""
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        _exit(f"{key}: cannot create {out}: {err.strerror or err}", IO_ERROR_EXIT)


def _cache_writable_or_exit(spec: TrackSpec) -> None:
    if spec.plannable_cache is not None:
        _writable_or_exit(Path(spec.plannable_cache), "plannable_cache")


def _composed_or_exit(overrides: list[str]):
    try:
        return composed_track(overrides)
    except ConfigError as err:
        _exit_config(err)


def _spec_or_exit(overrides: list[str]) -> TrackSpec:
    cfg = _composed_or_exit(overrides)
    try:
        return to_track_spec(cfg)
    except ConfigError as err:
        _exit_config(err)


def _matrix_spec_or_exit(overrides: list[str]):
    from slipplan.app.track_matrix import track_spec

    try:
        return track_spec(overrides)
    except ConfigError as err:
        _exit_config(err)


def _exit_config(err) -> None:
    _exit(f"invalid config: {err}", CONFIG_ERROR_EXIT)


def _exit(message: str, code: int) -> None:
    print(f"slipplan-track: {message}", file=sys.stderr)
    sys.exit(code)
