"""The ``slipplan`` command (Hydra app) and ``slipplan-batch`` (several runs in one process).

slipplan experiment=fig3
slipplan -m surface=snow,ice objective=none,energy basis.order=2,3
slipplan-batch --sweep study --chunk 0 --chunks 21

Every job of a command line is composed and validated before the first one
runs; any config error ends the command with exit code 2 and one line naming
the dotted key.
"""

from __future__ import annotations

import argparse
import logging
import sys
import time
from pathlib import Path

import hydra
from omegaconf import DictConfig

from slipplan.app.config import ConfigError, RunSpec, register_configs, to_run_spec
from slipplan.app.workflow import CONF_DIR

log = logging.getLogger("slipplan")
CONFIG_ERROR_EXIT = 2
#: Hydra flags after which nothing runs (help, printing the config, completion).
NO_RUN_FLAGS = ("help", "hydra_help", "version", "cfg", "info", "shell_completion")


def execute(spec: RunSpec, root: Path) -> Path:
    """Plan one run and store it under ``root/run_id``."""
    from slipplan.app.store import write_run
    from slipplan.planning import plan

    log.info("run %s: %s on %s, objective %s", spec.run_id, spec.scenario, spec.surface, spec.objective)
    result = plan(spec.problem, spec.options, n_output=spec.n_output)
    out = write_run(spec, result, root)
    log.info(
        "%s: %s, %d iterations, |0e| = %.2e -> %s",
        spec.run_id,
        result.status.name,
        result.iterations,
        result.final_error,
        out,
    )
    return out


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
    execute(_spec_or_exit(cfg), Path(cfg.output_root))


def _preflight(argv: list[str]) -> None:
    """Validate every job of this command line (exit 2 on the first bad one) before Hydra runs any."""
    from hydra._internal.utils import get_args_parser

    from slipplan.app.workflow import release_hydra, validate_jobs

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
    register_configs()
    _preflight(sys.argv[1:])
    app()


def batch_main(argv: list[str] | None = None) -> None:
    """Run several runs of a sweep config in one process (a chunk, or the runs at --indices)."""
    from slipplan.app.store import stored_run_is_complete
    from slipplan.app.workflow import compose_run, sweep_overrides

    ap = argparse.ArgumentParser(prog="slipplan-batch", description=batch_main.__doc__)
    ap.add_argument("--sweep", required=True, help="a config of conf/sweep/, e.g. study")
    ap.add_argument("--chunk", type=int, default=0, help="run every --chunks-th run from this one")
    ap.add_argument("--chunks", type=int, default=1)
    ap.add_argument("--indices", help="comma-separated run indices of the sweep (instead of --chunk)")
    ap.add_argument("--expect", help="comma-separated run_ids the indices must resolve to")
    ap.add_argument("--output-root", default=None)
    ap.add_argument(
        "--summary-out", default=None, help="also write these runs' summaries to one Parquet file"
    )
    args = ap.parse_args(argv)
    logging.basicConfig(level=logging.INFO, format="[%(asctime)s][%(name)s][%(levelname)s] - %(message)s")
    register_configs()
    runs = sweep_overrides(args.sweep)
    if args.indices:
        picks = [int(i) for i in args.indices.split(",")]
    else:
        picks = list(range(args.chunk, len(runs), args.chunks))
    log.info("sweep %s: %d of %d runs in this job", args.sweep, len(picks), len(runs))
    specs = [(_spec_or_exit(cfg), cfg) for cfg in (compose_run(runs[i]) for i in picks)]  # validate all first
    if args.expect and [s.run_id for s, _ in specs] != args.expect.split(","):
        sys.exit(f"slipplan-batch: the configs no longer resolve to {args.expect}; re-run snakemake")
    done = []
    for n, (spec, cfg) in enumerate(specs, 1):
        root = Path(args.output_root or cfg.output_root)
        if stored_run_is_complete(root / spec.run_id):
            log.info("[%d/%d] %s: stored and complete, skipped", n, len(specs), spec.run_id)
        else:
            log.info("[%d/%d] %s", n, len(specs), spec.run_id)
            execute(spec, root)
        done.append(str(root / spec.run_id / "summary.parquet"))
    if args.summary_out:
        from slipplan.app.aggregate import combine, inputs_provenance
        from slipplan.app.store import write_parquet

        write_parquet(combine(done), Path(args.summary_out), inputs_provenance(done))


if __name__ == "__main__":
    main()
