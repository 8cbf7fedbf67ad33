"""Structured configs (the schema of conf/) and their conversion to the planner's types.

This module and :mod:`slipplan.cli` are the only ones that know Hydra/OmegaConf.
``to_run_spec`` validates everything before any computation and names a bad
value by its full dotted key.
"""

from __future__ import annotations

import enum
import hashlib
import json
import math
from dataclasses import dataclass, field

import numpy as np
from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf

from slipplan.basis import FourierBasis
from slipplan.model import SlipModel
from slipplan.objectives import make_task
from slipplan.planner import PlannerOptions, PlanningProblem
from slipplan.robot import Robot
from slipplan.simulate import IntegratorOptions
from slipplan.surfaces import SURFACES, Surface


class StopRule(enum.Enum):
    first = "first"
    secondary = "secondary"


class FrictionTail(enum.Enum):
    saturate = "saturate"
    zero = "zero"
    literal = "literal"


class Objective(enum.Enum):
    none = "none"
    energy = "energy"
    slip = "slip"


@dataclass
class RobotConf:
    name: str = MISSING
    half_axle: float = MISSING
    wheel_radius: float = MISSING
    mass: float = MISSING
    inertia: float = MISSING
    wheel_inertia: float = MISSING


@dataclass
class SurfaceConf:
    name: str = MISSING
    c1: float = MISSING
    c2: float = MISSING
    c3: float = MISSING


@dataclass
class ModelConf:
    wheel_load: float | None = None  # F_Z [N]; null: m g / 2
    lateral_attenuation: float = 0.9  # k_s
    c4: float = 0.0
    c5: float = 0.0
    contact_speed_eps: float = 1e-8
    friction_tail: FrictionTail = FrictionTail.saturate
    energy_weight: list[float] = field(default_factory=lambda: [1.0, 1.0])


@dataclass
class ScenarioConf:
    name: str = MISSING
    start_pose: list[float] = MISSING  # (x, y, theta) [m, m, rad]
    start_velocity: list[float] = MISSING  # w_dot(0) = (x_dot, y_dot, l theta_dot, r phi1_dot, r phi2_dot)
    target: list[float] = MISSING  # y_d = (x, y, theta)
    T: float = MISSING


@dataclass
class ObjectiveConf:
    name: Objective = Objective.none
    decay1: float = 0.0  # gamma1 used when planner.decay[1] is null (the paper's value for this task)


@dataclass
class BasisConf:
    order: int = 2
    lambda0_head: list[float] = field(default_factory=lambda: [0.5, 0.01, 0.01])
    lambda0_tail: float = 0.001
    lambda0: list[float] | None = None  # the whole vector, overrides head/tail


@dataclass
class PlannerConf:
    decay: list[float | None] = field(default_factory=lambda: [0.5, None])  # [gamma0, gamma1|null]
    tol: float = 1e-4
    max_iter: int = 200
    stop_rule: StopRule = StopRule.first
    secondary_rtol: float = 1e-3
    secondary_max_iter: int = 500
    rtol: float = 1e-8
    atol: float = 1e-10


@dataclass
class SlipplanConf:
    robot: RobotConf = MISSING
    surface: SurfaceConf = MISSING
    model: ModelConf = field(default_factory=ModelConf)
    scenario: ScenarioConf = MISSING
    objective: ObjectiveConf = MISSING
    basis: BasisConf = MISSING
    planner: PlannerConf = MISSING
    experiment: str = ""  # preset name; empty for a run outside the presets
    output_root: str = "results/runs"
    n_output: int = 401


def register_configs() -> None:
    ConfigStore.instance().store(name="slipplan_schema", node=SlipplanConf)


class ConfigError(ValueError):
    """A config value that fails validation; the message names its dotted key."""


def _require(ok: bool, key: str, message: str) -> None:
    if not ok:
        raise ConfigError(f"{key}: {message}")


@dataclass(frozen=True)
class RunSpec:
    """Everything one planning run needs, in the planner's own types."""

    run_id: str
    experiment: str
    surface: str
    scenario: str
    objective: str
    problem: PlanningProblem
    options: PlannerOptions
    n_output: int
    resolved: dict


def run_config(cfg: DictConfig) -> dict:
    """The resolved run config as plain data (without where it is written)."""
    data = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    data.pop("hydra", None)
    data.pop("output_root", None)
    return data


def run_id(cfg: DictConfig) -> str:
    """Readable and stable: <experiment|run>-<surface>-<objective>-p<order>-<hash of the resolved config>."""
    data = run_config(cfg)
    digest = hashlib.sha256(json.dumps(data, sort_keys=True).encode()).hexdigest()[:10]
    head = data["experiment"] or "run"
    return f"{head}-{data['surface']['name']}-{data['objective']['name']}-p{data['basis']['order']}-{digest}"


def lambda0_vector(b: dict, n_per_input: int) -> np.ndarray:
    if b["lambda0"] is not None:
        lam = np.asarray(b["lambda0"], dtype=float)
        _require(
            lam.size == 2 * n_per_input, "basis.lambda0", f"needs {2 * n_per_input} entries, got {lam.size}"
        )
        return lam
    head = list(b["lambda0_head"])[:n_per_input]
    per = head + [b["lambda0_tail"]] * (n_per_input - len(head))
    return np.tile(np.asarray(per, dtype=float), 2)


def to_run_spec(cfg: DictConfig) -> RunSpec:
    """Validate ``cfg`` and convert it; raises :class:`ConfigError` naming the key."""
    d = run_config(cfg)
    sc, b, pl, md = d["scenario"], d["basis"], d["planner"], d["model"]
    _require(sc["T"] > 0, "scenario.T", f"must be > 0, got {sc['T']}")
    _require(len(sc["start_pose"]) == 3, "scenario.start_pose", "needs (x, y, theta)")
    _require(len(sc["start_velocity"]) == 5, "scenario.start_velocity", "needs 5 entries (w_dot)")
    _require(len(sc["target"]) == 3, "scenario.target", "needs (x, y, theta)")
    _require(
        all(map(math.isfinite, sc["start_pose"] + sc["start_velocity"] + sc["target"])),
        "scenario",
        "non-finite",
    )
    _require(b["order"] >= 0, "basis.order", f"must be an integer >= 0, got {b['order']}")
    _require(len(pl["decay"]) == 2, "planner.decay", "needs [gamma0, gamma1]")
    gamma0, gamma1 = pl["decay"]
    gamma1 = d["objective"]["decay1"] if gamma1 is None else gamma1
    _require(
        gamma0 is not None and gamma0 > 0 and gamma1 >= 0, "planner.decay", "needs gamma0 > 0, gamma1 >= 0"
    )
    _require(pl["tol"] > 0, "planner.tol", f"must be > 0, got {pl['tol']}")
    _require(pl["max_iter"] >= 1, "planner.max_iter", "must be >= 1")
    _require(0 < pl["rtol"] < 1 and pl["atol"] > 0, "planner.rtol", "needs 0 < rtol < 1 and atol > 0")
    _require(d["n_output"] >= 2, "n_output", "must be >= 2")
    known = SURFACES.get(d["surface"]["name"])
    surface = Surface(**d["surface"])
    _require(known is None or known == surface, "surface", f"{surface.name!r} differs from Table 2")
    try:
        robot = Robot(**d["robot"])
        model = SlipModel(
            robot=robot,
            surface=surface,
            wheel_load=md["wheel_load"],
            lateral_attenuation=md["lateral_attenuation"],
            c4=md["c4"],
            c5=md["c5"],
            contact_speed_eps=md["contact_speed_eps"],
            friction_tail=md["friction_tail"],
            energy_weight=tuple(md["energy_weight"]),
        )
    except ValueError as err:
        raise ConfigError(f"model: {err}") from None
    basis = FourierBasis(int(b["order"]), float(sc["T"]))
    x, y, th = sc["start_pose"]
    x0 = np.array([x, y, robot.half_axle * th, 0.0, 0.0, *sc["start_velocity"]])
    problem = PlanningProblem(
        model,
        x0,
        np.asarray(sc["target"], dtype=float),
        basis,
        lambda0_vector(b, basis.n_per_input),
        make_task(d["objective"]["name"], model.energy_weight),
    )
    options = PlannerOptions(
        decay=(float(gamma0), float(gamma1)),
        tol=pl["tol"],
        max_iter=pl["max_iter"],
        stop_rule=pl["stop_rule"],
        secondary_rtol=pl["secondary_rtol"],
        secondary_max_iter=pl["secondary_max_iter"],
        integrator=IntegratorOptions(rtol=pl["rtol"], atol=pl["atol"]),
    )
    return RunSpec(
        run_id(cfg),
        d["experiment"],
        surface.name,
        sc["name"],
        d["objective"]["name"],
        problem,
        options,
        d["n_output"],
        d,
    )
