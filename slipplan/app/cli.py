"""The ``slipplan`` command (Hydra app) and ``slipplan-batch`` (several runs in one process).

slipplan experiment=fig3
slipplan -m surface=snow,ice objective=none,energy basis.order=2,3
slipplan-batch --sweep study --chunk 0 --chunks 21

Every job of a command line is composed and validated before the first one
runs; any config error ends the command with exit code 2 and one line naming
the dotted key.  A run already stored and sound is skipped, so the same command
resumes; what the command prints and its exit codes: :mod:`slipplan.app.console`.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig

from slipplan.app import console
from slipplan.app.compose import CONF_DIR
from slipplan.app.config import CONSOLE_KEYS, ConfigError, RunSpec, register_configs, to_run_spec

log = logging.getLogger("slipplan")
CONFIG_ERROR_EXIT = 2
#: Hydra flags after which nothing runs (help, printing the config, completion).
NO_RUN_FLAGS = ("help", "hydra_help", "version", "cfg", "info", "shell_completion")
#: slipplan's own flags, read before Hydra parses the command line: each is a config key's value.
OWN_FLAGS = {"-v": "verbose=true", "--verbose": "verbose=true"}


def execute(spec: RunSpec, root: Path) -> Path:
    """Plan one run and store it under ``root/run_id`` (the root is checked first, before any planning)."""
    from slipplan.app.problem_config import ignored_discs
    from slipplan.app.store import write_run
    from slipplan.planning import plan

    check_writable(root)
    log.info("run %s: %s on %s, objective %s", spec.run_id, spec.scenario, spec.surface, spec.objective,
             extra=console.DETAIL)  # fmt: skip
    if (warning := ignored_discs(spec.resolved)) is not None:
        log.warning(warning)
    result = plan(spec.problem, spec.options, n_output=spec.n_output)
    console.stop_if_interrupted()
    try:
        out = write_run(spec, result, root)
    except OSError as err:  # a full disk: the summary, written last, is not there, so the run is incomplete
        _exit_io(f"could not store run {spec.run_id} in {root / spec.run_id}: {err.strerror or err}")
    outcome = (spec.run_id, result.status.name, result.iterations, result.final_error, out, result.message)
    console.report(console.Outcome(*outcome))
    return out


def run_or_skip(spec: RunSpec, root: Path) -> None:
    """Plan and store ``spec`` unless ``root/run_id`` holds it stored and sound; then report it as stored."""
    from slipplan.app.store import stored_run_is_complete

    if stored_run_is_complete(root / spec.run_id):
        console.report(console.stored_outcome(root / spec.run_id))
    else:
        execute(spec, root)


IO_ERROR_EXIT = 1


def check_writable(root: Path) -> None:
    """Exit with one line naming ``root`` unless a file can be created in it."""
    import tempfile

    try:
        root.mkdir(parents=True, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=root, prefix=".slipplan-check-"):
            pass
    except OSError as err:
        _exit_io(f"cannot write to the output root {root}: {err.strerror or err}")


def _exit_io(message: str) -> None:
    print(f"slipplan: {message}", file=sys.stderr)
    sys.exit(IO_ERROR_EXIT)


def _exit_with(err: Exception) -> None:
    print(f"slipplan: invalid config: {err}", file=sys.stderr)
    sys.exit(CONFIG_ERROR_EXIT)


def _spec_or_exit(cfg: DictConfig) -> RunSpec:
    try:
        return to_run_spec(cfg)
    except ConfigError as err:
        _exit_with(err)


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def app(cfg: DictConfig) -> None:
    from hydra.core.hydra_config import HydraConfig
    from hydra.types import RunMode

    console.stop_if_interrupted()
    console.set_console(bool(cfg.verbose))  # after Hydra configured this job's logging
    console.SESSION.strict = bool(cfg.strict)
    console.SESSION.multirun = HydraConfig.get().mode == RunMode.MULTIRUN
    try:
        run_or_skip(_spec_or_exit(cfg), Path(cfg.output_root))
    except Exception:  # Ctrl-C that compiled code turned into an error (numba's SystemError) is Ctrl-C
        console.stop_if_interrupted()
        raise


def _preflight(argv: list[str]) -> None:
    """Validate every job of this command line (exit 2 on the first bad one) before Hydra runs any."""
    from hydra._internal.utils import get_args_parser

    from slipplan.app.compose import release_hydra
    from slipplan.app.workflow import validate_jobs

    args, _ = get_args_parser().parse_known_args(argv)
    if any(getattr(args, flag, None) for flag in NO_RUN_FLAGS):
        return
    if args.config_path or args.config_name or args.config_dir:
        print("slipplan: custom --config-* given: each job is validated when it starts", file=sys.stderr)
        return
    start = time.perf_counter()
    try:
        n = validate_jobs(args.overrides, args.multirun)
    except ConfigError as err:
        _exit_with(err)
    finally:
        release_hydra()
    if args.multirun:
        print(f"slipplan: {n} jobs validated in {time.perf_counter() - start:.1f} s", file=sys.stderr)


def main() -> None:
    """``slipplan``: exit 0 when every run is stored (whatever its status), 1 on an I/O error, 2 on a
    config error, 3 with ``strict=true`` when a run did not converge, 130 after Ctrl-C."""
    console.record_interrupts()
    try:
        register_configs()
        sys.argv[1:] = with_multirun_root(with_own_flags(sys.argv[1:]))
        _preflight(sys.argv[1:])
        app()
    except KeyboardInterrupt:
        console.interrupted_exit()
    except SystemExit:
        if console.SESSION.interrupted:  # Ctrl-C, which Hydra reported as an error of its own
            console.interrupted_exit()
        raise
    console.strict_exit()


def with_own_flags(argv: list[str]) -> list[str]:
    """``-v`` (``--verbose``) as the override it stands for: ``verbose=true``."""
    return [OWN_FLAGS.get(arg, arg) for arg in argv]


def with_multirun_root(argv: list[str]) -> list[str]:
    """A multirun without an output_root gets its own: results/multirun/<its overrides, readable>-<hash>."""
    import hashlib
    import re

    from hydra._internal.utils import get_args_parser

    args, _ = get_args_parser().parse_known_args(argv)
    if not args.multirun or any(o.split("=", 1)[0].lstrip("+") == "output_root" for o in args.overrides):
        return argv
    runs = sorted(o for o in args.overrides if o.split("=", 1)[0].lstrip("+~") not in CONSOLE_KEYS)
    words = re.sub(r"[^A-Za-z0-9.-]+", "_", "_".join(runs)).strip("_")[:60] or "default"
    digest = hashlib.sha256(" ".join(runs).encode()).hexdigest()[:6]
    return [*argv, f"output_root=results/multirun/{words}-{digest}"]


def batch_main(argv: list[str] | None = None) -> None:
    """Run several runs of a sweep in one process: a chunk (every --chunks-th run from --chunk) or --indices.

    With --output-root each run gets its own directory there, and a run whose directory is stored
    and sound is skipped; with --chunk-out the chunk's runs go into one table per kind there.
    """
    ap = argparse.ArgumentParser(
        prog="slipplan-batch",
        description=batch_main.__doc__,
        formatter_class=argparse.ArgumentDefaultsHelpFormatter,
    )
    ap.add_argument("--sweep", required=True, help="a config of conf/sweep/, e.g. study")
    ap.add_argument("--chunk", type=int, default=0, help="run every --chunks-th run from this one")
    ap.add_argument("--chunks", type=int, default=1, help="the number of chunks the sweep is cut into")
    ap.add_argument("--indices", help="comma-separated run indices of the sweep (instead of --chunk)")
    ap.add_argument("--expect", help="comma-separated run_ids the indices must resolve to")
    store = ap.add_mutually_exclusive_group(required=True)
    store.add_argument("--output-root", help="a directory per run under this root (results/runs)")
    store.add_argument("--chunk-out", help="one table per kind for the whole chunk in this directory")
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    specs = _batch_specs(args)
    if args.chunk_out:
        _run_chunk(args.sweep, specs, Path(args.chunk_out))
    else:
        _run_each(specs, Path(args.output_root))


def _batch_specs(args) -> list[RunSpec]:
    """The validated runs of this job (exit 2 on a config error, exit 1 if --expect no longer holds)."""
    from slipplan.app.workflow import sweep_index, sweep_specs

    register_configs()
    n_runs = len(sweep_index(args.sweep))
    picks = (
        [int(i) for i in args.indices.split(",")]
        if args.indices
        else list(range(args.chunk, n_runs, args.chunks))
    )
    log.info("sweep %s: %d of %d runs in this job", args.sweep, len(picks), n_runs)
    try:
        specs = sweep_specs(args.sweep, picks)  # every run validated before the first starts
    except ConfigError as err:
        _exit_with(err)
    if args.expect and [s.run_id for s in specs] != args.expect.split(","):
        _exit_io(f"the configs of sweep {args.sweep} no longer resolve to {args.expect}; re-run snakemake")
    return specs


def _run_each(specs: list[RunSpec], root: Path) -> None:
    from slipplan.app.store import stored_run_is_complete

    for n, spec in enumerate(specs, 1):
        if stored_run_is_complete(root / spec.run_id):
            log.info("[%d/%d] %s: stored and sound, skipped", n, len(specs), spec.run_id)
        else:
            log.info("[%d/%d] %s", n, len(specs), spec.run_id)
            execute(spec, root)


def _run_chunk(sweep: str, specs: list[RunSpec], out: Path) -> None:
    from slipplan.app.store import provenance, write_chunk
    from slipplan.planning import plan

    check_writable(out)
    runs = []
    for n, spec in enumerate(specs, 1):
        result = plan(spec.problem, spec.options, n_output=spec.n_output)
        log.info("[%d/%d] %s: %s, |y(T) - y_d| = %.2e", n, len(specs), spec.run_id, result.status.name,
                 result.final_error)  # fmt: skip
        runs.append((spec, result))
    try:
        write_chunk(runs, out, provenance({"sweep": sweep, "runs": [s.run_id for s in specs]}))
    except OSError as err:
        _exit_io(f"could not store the chunk in {out}: {err.strerror or err}")


if __name__ == "__main__":
    main()
