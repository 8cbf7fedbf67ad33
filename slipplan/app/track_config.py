"""The config of ``slipplan-track`` (conf/track.yaml) and its conversion to the core's types.

The ``tracking`` and ``truth`` sections and the ``controller`` group are registered in Hydra's
ConfigStore from the core's dataclasses and the controller registry (which also gives the default
``matrix.controllers``: every controller, in its order), and the ``matrix`` section's keys are the
fields of :class:`~slipplan.analysis.mismatch_matrix.Matrix`, so their defaults and allowed values
live in one place.  :func:`to_track_spec` validates everything and names a bad value by its dotted key.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import asdict, dataclass, fields

from hydra import compose
from hydra.core.config_store import ConfigStore
from omegaconf import OmegaConf
from omegaconf.errors import OmegaConfBaseException

from slipplan.analysis.mismatch_matrix import Matrix
from slipplan.app.compose import initialize
from slipplan.app.config import ConfigError
from slipplan.app.errors import did_you_mean
from slipplan.model.surfaces import SURFACES
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.plant import PlantChoice
from slipplan.tracking.truth import Mismatch
from slipplan.validation import check, require

TOP_KEYS = ("plan", "output_root", "plannable_cache", "tracking", "truth", "controller", "matrix")
MATRIX_KEYS = tuple(f.name for f in fields(Matrix))
#: The sections that decide a closed loop's numbers (with its plan): their hash keys its directory.
LOOP_SECTIONS = ("tracking", "truth", "controller")
#: The ``truth`` keys of the plant (:class:`~slipplan.tracking.plant.PlantChoice`), besides the
#: mismatch's; a loop on the default plant hashes neither, so adding them renamed no stored loop.
PLANT_KEYS = ("plant", "mujoco")


def controller_settings(name: str):
    """The Settings dataclass of controller ``name``."""
    return CONTROLLERS[name].Settings


def register_track_configs() -> None:
    """The ``track_schema`` (tracking and truth sections, ``matrix.controllers``) and one
    ``controller`` option per registered controller."""
    store = ConfigStore.instance()
    schema = {
        "tracking": asdict(TrackingOptions()),
        "truth": {**asdict(Mismatch()), "plant": PlantChoice().name, "mujoco": asdict(MujocoOptions())},
        "matrix": {"controllers": list(CONTROLLERS)},
    }
    store.store(name="track_schema", node=schema)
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
    plannable_cache: str | None = None  # the directory of the cells' robust runs (None: kept in memory)
    plant: PlantChoice = PlantChoice()

    def settings_of(self, names) -> dict:
        """Each named controller's default settings, this spec's own for its controller."""
        return {n: self.settings if n == self.controller else controller_settings(n)() for n in names}

    def loop_id(self, plan_run_id: str) -> str:
        """``<plan_run_id>-<controller>-<hash of the resolved tracking, truth and controller sections>``:
        the name of the closed loop's directory under ``output_root``."""
        loop = {k: self.resolved[k] for k in LOOP_SECTIONS}
        if self.plant.name == "slipplan":  # the mujoco settings change nothing there
            loop["truth"] = {k: v for k, v in loop["truth"].items() if k not in PLANT_KEYS}
        digest = hashlib.sha256(json.dumps(loop, sort_keys=True).encode()).hexdigest()[:10]
        return f"{plan_run_id}-{self.controller}-{digest}"


def _section(d: dict, name: str, cls) -> object:
    data = d.get(name) or {}
    require(isinstance(data, dict), name, f"must be a section of settings, got {data!r}")
    known = [f.name for f in fields(cls)]
    extra = [k for k in data if k not in known]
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
        first = next(iter(str(err.msg).splitlines()), "")  # without OmegaConf's full_key/object_type lines
        raise ConfigError(f"{getattr(err, 'full_key', '') or 'config'}: {first}") from None


def to_track_spec(cfg) -> TrackSpec:
    """Validate the composed track config; :class:`ConfigError` names the dotted key."""
    d = resolved(cfg)
    extra = [k for k in d if k not in TOP_KEYS]
    require(not extra, extra[0] if extra else "", f"no such setting (settings: {', '.join(TOP_KEYS)})")
    missing = [k for k in TOP_KEYS if k not in d]
    require(not missing, missing[0] if missing else "", "missing (removed with '~'?)")
    require(isinstance(d["controller"], dict), "controller", "give a controller's name: controller=tvlqr")
    controller = dict(d["controller"])
    name = controller.pop("name", None)
    require(name in CONTROLLERS, "controller.name", f"must be one of {tuple(CONTROLLERS)}, got {name!r}")
    settings = _section({"controller": controller}, "controller", controller_settings(name))
    options = _section(d, "tracking", TrackingOptions)
    mismatch, plant = truth_of(d)
    matrix_of(d)  # the matrix section is checked too, so that a typo there fails here
    out = d["output_root"]
    require(isinstance(out, str) and out.strip() != "", "output_root", f"must be a directory, got {out!r}")
    cache = d["plannable_cache"]
    require(
        cache is None or (isinstance(cache, str) and cache.strip() != ""),
        "plannable_cache",
        f"must be a directory or null, got {cache!r}",
    )
    return TrackSpec(str(d["plan"]), name, settings, options, mismatch, out, d, cache, plant)


def truth_of(d: dict) -> tuple[Mismatch, PlantChoice]:
    """The ``truth`` section as the mismatch and the plant (``truth.plant``, ``truth.mujoco.*``)."""
    truth = d.get("truth") or {}
    require(isinstance(truth, dict), "truth", f"must be a section of settings, got {truth!r}")
    known = [f.name for f in fields(Mismatch)] + list(PLANT_KEYS)
    extra = [k for k in truth if k not in known]
    require(
        not extra,
        f"truth.{extra[0]}" if extra else "truth",
        f"no such setting{did_you_mean(extra[0], known) if extra else ''} (settings: {', '.join(known)})",
    )
    mismatch = _section({"truth": {k: v for k, v in truth.items() if k not in PLANT_KEYS}}, "truth", Mismatch)
    mujoco = _section({"truth.mujoco": truth.get("mujoco") or {}}, "truth.mujoco", MujocoOptions)
    mujoco = MujocoOptions(**{k: tuple(v) if isinstance(v, list) else v for k, v in asdict(mujoco).items()})
    plant = PlantChoice(truth.get("plant", "slipplan"), mujoco)
    plant.check(mismatch)
    return mismatch, plant


def matrix_of(d: dict) -> Matrix:
    """The ``matrix`` section as :class:`~slipplan.analysis.mismatch_matrix.Matrix`."""
    m = d.get("matrix") or {}
    require(isinstance(m, dict), "matrix", f"must be a section of settings, got {m!r}")
    m = dict(m)
    extra = [k for k in m if k not in MATRIX_KEYS]
    require(
        not extra,
        f"matrix.{extra[0]}" if extra else "matrix",
        f"no such setting (settings: {', '.join(MATRIX_KEYS)})",
    )
    missing = [k for k in MATRIX_KEYS if k not in m]
    require(not missing, f"matrix.{missing[0]}" if missing else "matrix", "missing")
    for key in MATRIX_KEYS:
        if key not in ("position_noise", "heading_noise", "trials"):
            require(isinstance(m[key], list), f"matrix.{key}", f"must be a list, got {m[key]!r}")
    require(bool(m["controllers"]), "matrix.controllers", "must name at least one controller")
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
    check("matrix.trials", m["trials"])
    as_tuple = {k: tuple(m[k]) for k in MATRIX_KEYS if isinstance(m[k], list)}
    return Matrix(**{**m, **as_tuple})


def compose_track(overrides: list[str]):
    """conf/track.yaml with ``overrides`` (the compose API, as ``slipplan-track`` sees it)."""
    initialize()
    register_track_configs()
    return compose(config_name="track", overrides=list(overrides))


def composed_track(overrides: list[str]):
    """:func:`compose_track`, or :class:`ConfigError` in one line naming the dotted key (with a close
    name and the section's settings for an unknown one)."""
    from hydra.errors import HydraException

    from slipplan.app.errors import composition_error

    try:
        return compose_track(overrides)
    except (HydraException, OmegaConfBaseException, ValueError) as err:
        message = composition_error(overrides, err)
        key = message.split(":")[0]
        if message.endswith(": no such setting") and "." in key:
            section, _, name = key.rpartition(".")
            known = track_keys(section, overrides)
            message += f"{did_you_mean(name, known)} (settings: {', '.join(known)})"
        raise ConfigError(message) from None


def track_keys(section: str, overrides: list[str]) -> list[str]:
    """The settings of a section of the track config (``controller``: of the chosen controller)."""
    if section == "controller":
        chosen = [o.split("=", 1)[1] for o in overrides if o.startswith("controller=")]
        name = chosen[-1] if chosen and chosen[-1] in CONTROLLERS else compose_track([]).controller.name
        return [f.name for f in fields(controller_settings(name))]
    return {
        "tracking": [f.name for f in fields(TrackingOptions)],
        "truth": [f.name for f in fields(Mismatch)] + list(PLANT_KEYS),
        "truth.mujoco": [f.name for f in fields(MujocoOptions)],
        "matrix": list(MATRIX_KEYS),
    }.get(section, [])
