"""What the Snakefile and slipplan-batch need from the configs: the runs of a sweep.

The grid is read from conf/sweep/<name>.yaml's ``hydra.sweeper.params`` with
Hydra's own override parser, so Hydra and Snakemake cannot disagree about it.
The run index of a sweep (run_id, overrides, cost hint) is cached on disk, keyed by a hash of
conf/ and of this package's config code; any change there recomputes it.
"""

from __future__ import annotations

import copy
import difflib
import functools
import hashlib
import heapq
import json
import re
from dataclasses import fields
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra._internal.core_plugins.basic_sweeper import BasicSweeper
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from hydra.errors import HydraException
from omegaconf import DictConfig
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.atomic import write_atomic
from slipplan.app.config import (
    ConfigError,
    RunSpec,
    register_configs,
    run_config,
    run_id,
    spec_of,
    to_run_spec,
)

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
INDEX_DIR = Path(".snakemake") / "slipplan-index"
#: The code that decides a sweep's configs: the schema, the expansion, and the defaults and registries
#: the schema takes from the core.  A change to any of them recomputes the run index.
CONFIG_CODE = (
    "app/config.py",
    "app/workflow.py",
    "model/surfaces.py",
    "model/robot.py",
    "model/params.py",
    "planning/problem.py",
    "planning/planner.py",
    "simulation/simulate.py",
)
#: The config groups whose options are a section of their own with no defaults list (composed one at a time).
LEAF_GROUPS = frozenset({"surface", "robot", "scenario", "objective", "basis"})
SECONDARY_COST = 15  # a stop_rule=secondary run with a secondary task takes ~15x the iterations


def compose_run(overrides: list[str], return_hydra_config: bool = False):
    """The config of conf/config.yaml with ``overrides``, as ``slipplan`` would see it."""
    _initialize()
    return compose(config_name="config", overrides=list(overrides), return_hydra_config=return_hydra_config)


def compose_runs(override_lists: list[list[str]]) -> list[DictConfig]:
    """The config of each override list, exactly as :func:`compose_run` gives it, at a fraction of the cost.

    A sweep's runs differ in a few overrides; :func:`composer` composes each group option once.
    """
    compose_one = composer()
    return [compose_one(overrides) for overrides in override_lists]


def composer():
    """A function overrides -> config like :func:`compose_run`, composing each group option once.

    Choices of a leaf group (one whose options are a section of their own, with no defaults list:
    ``surface``, ``robot``, ``scenario``, ``objective``, ``basis``) are composed one at a time in
    the context of the run's other choices (``experiment``, ``+sweep``, ...), and their section is
    put into that context's config; the value overrides (``basis.order=3``) are then applied by
    Hydra's own override code, as ``compose`` applies them after composing the defaults list.
    """
    parser = OverridesParser.create()
    groups, leaves = config_groups(), LEAF_GROUPS
    cache: dict[tuple[str, ...], DictConfig] = {}

    def cached(choices: tuple[str, ...]) -> DictConfig:
        if choices not in cache:
            cache[choices] = compose_run(list(choices))
        return cache[choices]

    def compose_one(overrides: list[str]) -> DictConfig:
        parsed = parser.parse_overrides(list(overrides))
        group_choices = [o for o in parsed if _composed_with(o, groups)]
        leaf = [o for o in group_choices if o.key_or_group in leaves and o.package is None and not o.is_add()]
        context = tuple(o.input_line for o in group_choices if o not in leaf)
        cfg = copy.deepcopy(cached(context))
        for choice in leaf:
            section = cached((*context, choice.input_line))[choice.key_or_group]
            cfg[choice.key_or_group] = copy.deepcopy(section)
        values = [o for o in parsed if not _composed_with(o, groups)]
        ConfigLoaderImpl._apply_overrides_to_config(values, cfg)
        return cfg

    return compose_one


def _composed_with(override, groups) -> bool:
    """True for an override that changes the defaults list or Hydra's own config (``hydra/launcher=slurm``,
    ``hydra.sweep.dir=...``): it goes into the compose; every other one is applied after it."""
    key = override.key_or_group
    return key in groups or "/" in key or override.package is not None or override.is_hydra_override()


@functools.cache
def config_groups() -> frozenset[str]:
    """The config groups: conf/'s folders and those registered in Hydra's ConfigStore (surface, robot)."""
    _initialize()
    stored = {name for name, node in ConfigStore.instance().repo.items() if isinstance(node, dict)}
    return frozenset({p.name for p in CONF_DIR.iterdir() if p.is_dir()} | stored)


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
        compose_one = composer()
        for job in jobs:
            to_run_spec(compose_one(job))
    except ConfigError as err:
        raise ConfigError(f"{err}" + (f" (in the job {' '.join(job)})" if multirun else "")) from None
    except (HydraException, OmegaConfBaseException, ValueError) as err:  # ValueError: `surface=null`
        raise ConfigError(composition_error(job, err)) from None
    return len(jobs)


def composition_error(job: list[str], err: Exception) -> str:
    """Hydra's composition error in one line, with the options or keys there are and a close match."""
    text = f"{err} {err.__cause__ or ''}"
    missing = re.search(r"Could not find '([\w/]+)/([^']+)'", text)
    if missing:
        group, choice = missing.groups()
        options = re.findall(r"^\t(\S+)$", text, flags=re.M)
        listed = f" (options: {', '.join(options)})" if options else ""
        return f"{group}={choice}: {group} has no option {choice!r}{did_you_mean(choice, options)}{listed}"
    unknown = re.search(r"Could not override '([^']*)'", text)
    if unknown:
        key = unknown.group(1)
        if not key:
            return f"{' '.join(job)}: an override needs a key (key=value)"
        section, _, name = key.rpartition(".")
        known = [f"{section}.{k}" if section else k for k in schema_keys(section)]
        return f"{key}: no such setting{did_you_mean(key, known)}"
    invalid = re.search(r"Invalid value '([^']*)', expected one of \[([^\]]*)\]", text)
    if invalid:
        value, allowed = invalid.groups()
        key = re.search(r"full_key: (\S+)", text)
        where = key.group(1) if key else " ".join(job)
        return f"{where}: must be one of {allowed}, got {value!r}{did_you_mean(value, allowed.split(', '))}"
    converted = re.search(r"Value '([^']*)' of type '\w+' could not be converted to (\w+)", text)
    if converted:
        key = re.search(r"full_key: (\S+)", text)
        kind = {"Float": "a number", "Integer": "an integer"}.get(converted.group(2), converted.group(2))
        return f"{key.group(1) if key else ' '.join(job)}: must be {kind}, got {converted.group(1)!r}"
    if "Config group override must be a string" in text:
        return f"{' '.join(job)}: a config group needs the name of one of its options"
    first = next((line.strip() for line in str(err).splitlines() if line.strip()), type(err).__name__)
    return f"{' '.join(job)}: {first}"


def did_you_mean(name: str, names) -> str:
    close = difflib.get_close_matches(name, list(names), n=1)
    return f"; did you mean {close[0]!r}?" if close else ""


def schema_keys(section: str) -> list[str]:
    """The settings of a config section ('' for the top level: its keys and config groups)."""
    from slipplan.app.config import SECTIONS, SlipplanConf

    if not section:
        return sorted({f.name for f in fields(SlipplanConf)} | set(config_groups()))
    schema = SECTIONS.get(section)
    return [f.name for f in fields(schema)] if schema else []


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


def experiment_spec(name: str, *overrides: str):
    """The run of conf/experiment/<name>.yaml (with ``overrides``) in the planner's own types."""
    return to_run_spec(compose_run([f"experiment={name}", *overrides]))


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
