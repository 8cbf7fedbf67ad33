"""What the Snakefile and slipplan-batch need from the configs: the runs of a sweep.

The grid is read from conf/sweep/<name>.yaml's ``hydra.sweeper.params`` with
Hydra's own override parser, so Hydra and Snakemake cannot disagree about it.
Composing a config costs ~0.3 s, so the run index of a sweep (run_id, overrides,
cost hint) is cached on disk, keyed by a hash of conf/ and of this package's
config code; any change there recomputes it.
"""

from __future__ import annotations

import functools
import hashlib
import heapq
import json
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.atomic import write_atomic
from slipplan.app.config import ConfigError, register_configs, run_id, to_run_spec

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
INDEX_DIR = Path(".snakemake") / "slipplan-index"
SECONDARY_COST = 15  # a stop_rule=secondary run with a secondary task takes ~15x the iterations


def compose_run(overrides: list[str], return_hydra_config: bool = False):
    """The config of conf/config.yaml with ``overrides``, as ``slipplan`` would see it."""
    _initialize()
    return compose(config_name="config", overrides=list(overrides), return_hydra_config=return_hydra_config)


@functools.cache
def _initialize() -> None:
    register_configs()
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")  # stays initialized


def job_overrides(overrides: list[str], multirun: bool) -> list[list[str]]:
    """The override list of every job ``slipplan [-m] overrides`` runs, as Hydra's BasicSweeper makes them."""
    if not multirun:
        return [list(overrides)]
    parser = OverridesParser.create()
    fixed = [o.input_line for o in parser.parse_overrides(list(overrides)) if not o.is_sweep_override()]
    cfg = compose_run(fixed, return_hydra_config=True)
    params = [f"{k}={v}" for k, v in (cfg.hydra.sweeper.params or {}).items()]
    return BasicSweeper.split_arguments(parser.parse_overrides(params + list(overrides)), None)[0]


def validate_jobs(overrides: list[str], multirun: bool) -> int:
    """Compose and validate every job before any runs; :class:`ConfigError` names the first bad one."""
    job = overrides
    try:
        jobs = job_overrides(overrides, multirun)
        for job in jobs:
            to_run_spec(compose_run(job))
    except (HydraException, OmegaConfBaseException) as err:
        cause = f" ({str(err.__cause__).strip()})" if err.__cause__ else ""
        raise ConfigError(f"{' '.join(job)}: {str(err).strip()}{cause}") from None
    except ConfigError as err:
        raise ConfigError(f"{err}" + (f" (in the job {' '.join(job)})" if multirun else "")) from None
    return len(jobs)


def release_hydra() -> None:
    """Clear the compose API's global state, so that ``hydra.main`` can initialize its own."""
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    _initialize.cache_clear()


@functools.cache
def sweep_overrides(name: str) -> list[list[str]]:
    """One override list per run of conf/sweep/<name>.yaml, in Hydra's BasicSweeper order."""
    return job_overrides([f"+sweep={name}"], multirun=True)


def override_value(overrides: list[str], key: str) -> str | None:
    """The value that ``overrides`` give ``key`` (None if none does)."""
    return next((o.split("=", 1)[1] for o in overrides if o.split("=", 1)[0] == key), None)


def cost_hint(cfg) -> float:
    """A relative cost: horizon x number of parameters, more for a long secondary phase."""
    n_params = 2 * (2 * cfg.basis.order + 1)
    slow = cfg.planner.stop_rule.name == "secondary" and cfg.objective.name.name != "none"
    return cfg.scenario.T * n_params * (SECONDARY_COST if slow else 1)


def _conf_hash() -> str:
    h = hashlib.sha256()
    package = Path(__file__).resolve().parents[1]  # what expands a sweep: the config code and the
    code = [package / f for f in ("app/config.py", "app/workflow.py", "model/surfaces.py", "model/robot.py")]
    for path in sorted(CONF_DIR.rglob("*.yaml")) + code:
        h.update(str(path.relative_to(CONF_DIR.parent)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@functools.cache
def sweep_index(name: str) -> list[dict]:
    """[{index, run_id, overrides, cost}] for every run of a sweep (cached on disk)."""
    cache = INDEX_DIR / f"{name}-{_conf_hash()}.json"
    try:
        return json.loads(cache.read_text())
    except (OSError, ValueError):  # missing, or left truncated by an older version: recompute
        pass
    index = []
    for i, overrides in enumerate(sweep_overrides(name)):
        cfg = compose_run(overrides)
        index.append({"index": i, "run_id": run_id(cfg), "overrides": overrides, "cost": cost_hint(cfg)})
    ids = [r["run_id"] for r in index]
    if len(set(ids)) != len(ids):
        raise ValueError(f"sweep {name!r}: two runs resolve to the same config")
    write_atomic(cache, lambda tmp: Path(tmp).write_text(json.dumps(index)))
    return index


def balanced_chunks(index: list[dict], n_chunks: int) -> list[list[dict]]:
    """Longest-processing-time-first assignment of runs to ``n_chunks`` jobs by cost hint."""
    heap = [(0.0, k) for k in range(n_chunks)]
    chunks: list[list[dict]] = [[] for _ in range(n_chunks)]
    for run in sorted(index, key=lambda r: (-r["cost"], r["index"])):
        load, k = heapq.heappop(heap)
        chunks[k].append(run)
        heapq.heappush(heap, (load + run["cost"], k))
    return [sorted(c, key=lambda r: r["index"]) for c in chunks if c]


def experiment_spec(name: str, *overrides: str):
    """The run of conf/experiment/<name>.yaml (with ``overrides``) in the planner's own types."""
    return to_run_spec(compose_run([f"experiment={name}", *overrides]))


def sweep_experiments(name: str) -> list[str]:
    """The experiments of conf/sweep/<name>.yaml, in its order (the paper's twelve runs for ``paper``)."""
    return [override_value(o, "experiment") for o in sweep_overrides(name)]
