"""What the Snakefile and slipplan-batch need from the configs: the runs of a sweep.

The grid is read from conf/sweep/<name>.yaml's ``hydra.sweeper.params`` with
Hydra's own override parser, so Hydra and Snakemake cannot disagree about it.
The run index of a sweep (run_id, overrides, cost hint) is cached on disk, keyed by a hash of
conf/ and of this package's config code; any change there recomputes it.  The configs
themselves are composed by :mod:`slipplan.app.compose`.
"""

from __future__ import annotations

import functools
import hashlib
import heapq
import json
from pathlib import Path

from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.atomic import write_atomic
from slipplan.app.compose import CONF_DIR, compose_run, compose_runs, composer
from slipplan.app.config import ConfigError, RunSpec, run_config, run_id, spec_of, to_run_spec
from slipplan.app.errors import composition_error, did_you_mean

INDEX_DIR = Path(".snakemake") / "slipplan-index"
#: The code that decides a sweep's configs: the schema, the compose, the expansion, and the defaults and
#: registries the schema takes from the core.  A change to any of them recomputes the run index.
CONFIG_CODE = (
    "app/config.py",
    "app/compose.py",
    "app/workflow.py",
    "model/surfaces.py",
    "model/robot.py",
    "model/params.py",
    "planning/objectives.py",
    "planning/problem.py",
    "planning/planner.py",
    "simulation/simulate.py",
)
SECONDARY_COST = 15  # a stop_rule=secondary run with a secondary task takes ~15x the iterations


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
        compose_one = composer()
        for job in jobs:
            to_run_spec(compose_one(job))
    except ConfigError as err:
        raise ConfigError(f"{err}" + (f" (in the job {' '.join(job)})" if multirun else "")) from None
    except (HydraException, OmegaConfBaseException, ValueError) as err:  # ValueError: `surface=null`
        raise ConfigError(composition_error(job, err)) from None
    return len(jobs)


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
    code = [package / f for f in CONFIG_CODE]
    for path in sorted(CONF_DIR.rglob("*.yaml")) + code:
        h.update(str(path.relative_to(CONF_DIR.parent)).encode())
        h.update(path.read_bytes())
    return h.hexdigest()[:16]


@functools.cache
def sweep_index(name: str) -> list[dict]:
    """[{index, run_id, overrides, cost, config}] for every run of a sweep (cached on disk).

    ``config`` is the run's resolved config as plain data, so that a job reads its runs' configs
    from the index instead of composing them.
    """
    cache = INDEX_DIR / f"{name}-{_conf_hash()}.json"
    try:
        return json.loads(cache.read_text())
    except (OSError, ValueError):  # missing, or left truncated by an older version: recompute
        pass
    index = []
    for i, (overrides, cfg) in enumerate(zip(runs := sweep_overrides(name), compose_runs(runs), strict=True)):
        entry = {"index": i, "run_id": run_id(cfg), "overrides": overrides, "cost": cost_hint(cfg)}
        index.append({**entry, "config": run_config(cfg)})
    ids = [r["run_id"] for r in index]
    if len(set(ids)) != len(ids):
        raise ValueError(f"sweep {name!r}: two runs resolve to the same config")
    write_atomic(cache, lambda tmp: Path(tmp).write_text(json.dumps(index)))
    return index


def sweep_specs(name: str, indices: list[int]) -> list[RunSpec]:
    """The runs at ``indices`` of a sweep, validated, from the configs its index holds (no compose)."""
    index = sweep_index(name)
    return [spec_of(index[i]["config"]) for i in indices]


def balanced_chunks(index: list[dict], n_chunks: int) -> list[list[dict]]:
    """Longest-processing-time-first assignment of runs to ``n_chunks`` jobs by cost hint."""
    heap = [(0.0, k) for k in range(n_chunks)]
    chunks: list[list[dict]] = [[] for _ in range(n_chunks)]
    for run in sorted(index, key=lambda r: (-r["cost"], r["index"])):
        load, k = heapq.heappop(heap)
        chunks[k].append(run)
        heapq.heappush(heap, (load + run["cost"], k))
    return [sorted(c, key=lambda r: r["index"]) for c in chunks if c]


def sweep_names() -> list[str]:
    """The sweeps of conf/sweep/."""
    return sorted(p.stem for p in (CONF_DIR / "sweep").glob("*.yaml"))


def check_sweep(name: str) -> None:
    """:class:`ConfigError` unless conf/sweep/<name>.yaml exists, with a close name and the list."""
    names = sweep_names()
    if name not in names:
        raise ConfigError(
            f"sweep={name}: no such sweep{did_you_mean(name, names)} (sweeps: {', '.join(names)})"
        )


def sweep_experiments(name: str) -> list[str]:
    """The experiments of conf/sweep/<name>.yaml, in its order (the paper's twelve runs for ``paper``)."""
    return [override_value(o, "experiment") for o in sweep_overrides(name)]
