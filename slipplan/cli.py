"""The ``slipplan`` command (Hydra app) and ``slipplan-batch`` (several runs in one process).

slipplan experiment=fig3
slipplan -m surface=snow,ice objective=none,energy basis.order=2,3
slipplan-batch --sweep study --chunk 0 --chunks 21
"""

from __future__ import annotations

import argparse
import logging
import sys
from pathlib import Path

import hydra
from omegaconf import DictConfig

from slipplan.config import ConfigError, RunSpec, register_configs, to_run_spec
from slipplan.workflow import CONF_DIR

log = logging.getLogger("slipplan")
register_configs()


def execute(spec: RunSpec, root: Path) -> Path:
    """Plan one run and store it under ``root/run_id``."""
    from slipplan.planner import plan
    from slipplan.store import write_run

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


def _spec_or_exit(cfg: DictConfig) -> RunSpec:
    try:
        return to_run_spec(cfg)
    except ConfigError as err:
        print(f"slipplan: invalid config: {err}", file=sys.stderr)
        sys.exit(2)


@hydra.main(version_base="1.3", config_path=str(CONF_DIR), config_name="config")
def app(cfg: DictConfig) -> None:
    execute(_spec_or_exit(cfg), Path(cfg.output_root))


def main() -> None:
    app()


def batch_main(argv: list[str] | None = None) -> None:
    """Run several runs of a sweep config in one process (a chunk, or the runs at --indices)."""
    from slipplan.workflow import compose_run, sweep_overrides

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
    for spec, cfg in specs:
        root = Path(args.output_root or cfg.output_root)
        stored = root / spec.run_id / "summary.parquet"
        if stored.exists():  # resume: a run's summary is written last, so it is complete
            log.info("%s: stored, skipped", spec.run_id)
        else:
            execute(spec, root)
        done.append(str(stored))
    if args.summary_out:
        from slipplan.aggregate import combine, inputs_provenance
        from slipplan.store import write_parquet

        write_parquet(combine(done), Path(args.summary_out), inputs_provenance(done))


if __name__ == "__main__":
    main()
