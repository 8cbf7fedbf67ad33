"""Hydra's compose API on conf/: one run's config, or a sweep's, composing each group option once.

The compose API is initialized once per process (:func:`initialize`) and stays so;
:func:`release_hydra` clears it for ``hydra.main``.
"""

from __future__ import annotations

import copy
import functools
from pathlib import Path

from hydra import compose, initialize_config_dir
from hydra._internal.config_loader_impl import ConfigLoaderImpl
from hydra.core.config_store import ConfigStore
from hydra.core.global_hydra import GlobalHydra
from hydra.core.override_parser.overrides_parser import OverridesParser
from omegaconf import DictConfig

from slipplan.app.config import register_configs, to_run_spec

CONF_DIR = Path(__file__).resolve().parents[2] / "conf"
#: The config groups whose options are a section of their own with no defaults list (composed one at a time).
LEAF_GROUPS = frozenset({"surface", "robot", "scenario", "objective", "basis"})


def compose_run(overrides: list[str], return_hydra_config: bool = False):
    """The config of conf/config.yaml with ``overrides``, as ``slipplan`` would see it."""
    initialize()
    return compose(config_name="config", overrides=list(overrides), return_hydra_config=return_hydra_config)


def compose_runs(override_lists: list[list[str]]) -> list[DictConfig]:
    """The config of each override list, exactly as :func:`compose_run` gives it, at a fraction of the cost.

    A sweep's runs differ in a few overrides; :func:`composer` composes each group option once.
    """
    compose_one = composer()
    return [compose_one(overrides) for overrides in override_lists]


@functools.cache
def composer():
    """A function overrides -> config like :func:`compose_run`, composing each group option once.

    One per process: conf/ does not change while it runs, so every compose is kept.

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
    initialize()
    stored = {name for name, node in ConfigStore.instance().repo.items() if isinstance(node, dict)}
    return frozenset({p.name for p in CONF_DIR.iterdir() if p.is_dir()} | stored)


@functools.cache
def initialize() -> None:
    """Register the structured configs and initialize the compose API on conf/ (once per process)."""
    register_configs()
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    initialize_config_dir(config_dir=str(CONF_DIR), version_base="1.3")  # stays initialized


def release_hydra() -> None:
    """Clear the compose API's global state, so that ``hydra.main`` can initialize its own."""
    if GlobalHydra.instance().is_initialized():
        GlobalHydra.instance().clear()
    initialize.cache_clear()


def experiment_spec(name: str, *overrides: str):
    """The run of conf/experiment/<name>.yaml (with ``overrides``, each a ``key=value`` string) in the
    planner's own types."""
    for o in overrides:
        if not isinstance(o, str):
            raise TypeError(
                f"give each override as a string, experiment_spec({name!r}, 'key=value', ...), got {o!r}"
            )
    return to_run_spec(compose_run([f"experiment={name}", *overrides]))
