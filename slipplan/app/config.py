"""Structured configs (the schema of conf/) and their conversion to the planner's types.

Only :mod:`slipplan.app` knows Hydra/OmegaConf.  The schema takes its defaults from the core's
own dataclasses, the allowed values come from :mod:`slipplan.validation`, the ``surface``
and ``robot`` config groups are registered from Table 2 and the robot registry of
:mod:`slipplan.model`, and the ``objective`` group from the secondary tasks' own decay rates
(:data:`slipplan.planning.objectives.DECAY1`), so none of them is written twice.  Every planner
key is the name of a field of :class:`~slipplan.planning.problem.PlannerOptions` or
:class:`~slipplan.simulation.simulate.IntegratorOptions`.  ``to_run_spec`` validates
everything before any computation and names a bad value by its full dotted key.
"""

from __future__ import annotations

import enum
import hashlib
import json
from dataclasses import asdict, dataclass, field, fields
from typing import Any

from hydra.core.config_store import ConfigStore
from omegaconf import MISSING, DictConfig, OmegaConf
from omegaconf.errors import OmegaConfBaseException

from slipplan.app.problem_config import planning_problem
from slipplan.model.params import FRICTION_TAILS, SlipModel
from slipplan.model.robot import ROBOTS, Robot
from slipplan.model.surfaces import SURFACES
from slipplan.planning.methods import METHODS as PLANNER_METHODS
from slipplan.planning.objectives import DECAY1, OBJECTIVES
from slipplan.planning.problem import N_OUTPUT, STOP_RULES, PlannerOptions, PlanningProblem, validate
from slipplan.simulation.options import METHODS, IntegratorOptions
from slipplan.validation import InvalidValue, check, require

ConfigError = InvalidValue  # a config value that fails validation; the message names its dotted key


def _choices(name: str, values) -> type[enum.Enum]:
    return enum.Enum(name, {v: v for v in values})


StopRule = _choices("StopRule", STOP_RULES)
FrictionTail = _choices("FrictionTail", FRICTION_TAILS)
Objective = _choices("Objective", OBJECTIVES)
Integrator = _choices("Integrator", METHODS)
Fallback = _choices("Fallback", (*METHODS, "none"))
Method = _choices("Method", PLANNER_METHODS)

_MODEL, _PLANNER, _INTEGRATOR = SlipModel(), PlannerOptions(), IntegratorOptions()


@dataclass
class RobotConf:
    name: str = MISSING
    half_axle: float = MISSING
    wheel_radius: float = MISSING
    mass: float = MISSING
    inertia: float = MISSING
    wheel_inertia: float = MISSING
    torque_limit: float = Robot.torque_limit  # N m per wheel; a closed loop's clip (docs/tracking.md)


@dataclass
class SurfaceConf:
    name: str = MISSING
    c1: float = MISSING
    c2: float = MISSING
    c3: float = MISSING


@dataclass
class ModelConf:
    wheel_load: float | None = _MODEL.wheel_load  # F_Z [N]; null: m g / 2
    wheel_load_split: float = _MODEL.wheel_load_split  # share of the normal force on wheel 1
    lateral_attenuation: float = _MODEL.lateral_attenuation  # k_s
    c4: float = _MODEL.c4
    c5: float = _MODEL.c5
    contact_speed_eps: float = _MODEL.contact_speed_eps
    friction_tail: FrictionTail = FrictionTail[_MODEL.friction_tail]
    energy_weight: list[float] = field(default_factory=lambda: list(_MODEL.energy_weight))


@dataclass
class ScenarioConf:
    name: str = MISSING
    start_pose: list[float] = MISSING  # (x, y, theta) [m, m, rad]
    start_velocity: list[float] = MISSING  # w_dot(0) = (x_dot, y_dot, l theta_dot, r phi1_dot, r phi2_dot)
    target: list[float] = MISSING  # y_d = (x, y, theta)
    T: float = MISSING
    obstacles: list[Any] = field(default_factory=list)  # discs [x, y, r] [m], footprint in r (checked)


@dataclass
class ObjectiveConf:
    """1S_en (Eq. 36), 1S_slip (Eq. 37) or none; an option per name is registered with the task's gamma1."""

    name: Objective = Objective.none
    decay1: float = DECAY1["none"]  # gamma1 used when planner.decay[1] is null (the task's ``decay``)
    margin: float = 0.05  # m: the obstacle task's clearance
    torque_limit: float | None = None  # N m: the torque task's |u_i| bound; null: robot.torque_limit
    tasks: list[str] = field(default_factory=list)  # a stack's tasks, in decreasing priority
    decays: list[float] | None = None  # a stack's rate per task (times decay1); null: each task's own


@dataclass
class BasisConf:
    """lambda0 per wheel: ``lambda0_head``, then ``lambda0_tail`` for the rest (the paper's
    (0.5, 0.01, 0.01, 0.001, ...) of Sect. 5 by default), or the whole vector in ``lambda0``."""

    order: int = MISSING
    lambda0_head: list[float] = field(default_factory=lambda: [0.5, 0.01, 0.01])
    lambda0_tail: float = 0.001
    lambda0: list[float] | None = None  # the whole vector, overrides head/tail


@dataclass
class PlannerConf:
    decay: list[float | None] = field(default_factory=lambda: [_PLANNER.decay[0], None])
    tol: float = _PLANNER.tol
    max_iter: int = _PLANNER.max_iter
    stop_rule: StopRule = StopRule[_PLANNER.stop_rule]
    secondary_rtol: float = _PLANNER.secondary_rtol
    secondary_max_iter: int = _PLANNER.secondary_max_iter
    max_run_s: float | None = _PLANNER.max_run_s  # null (default): no wall-clock budget
    method: Method = Method[_PLANNER.method]
    damping0: float = _PLANNER.damping0
    damping_factor: float = _PLANNER.damping_factor
    damping_max: float = _PLANNER.damping_max
    trust_radius: float = _PLANNER.trust_radius
    optimality_tol: float = _PLANNER.optimality_tol
    optimizer_max_iter: int = _PLANNER.optimizer_max_iter
    rtol: float = _INTEGRATOR.rtol
    atol: float = _INTEGRATOR.atol
    max_steps: int = _INTEGRATOR.max_steps
    max_simulation_s: float | None = _INTEGRATOR.max_simulation_s  # null: no time budget
    integrator: Integrator = Integrator[_INTEGRATOR.integrator]
    fallback: Fallback = Fallback[_INTEGRATOR.fallback or "none"]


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
    output_root: str = "results/single"  # a multirun without one: results/multirun/<its overrides>
    n_output: int = N_OUTPUT
    strict: bool = False  # exit 3 unless every run of the command converged (docs/configuration.md)
    verbose: bool = False  # `slipplan -v`: every iteration on the console, not one line per run


#: Keys that say how the command runs, not what a run is: not in the run's config, nor in its run_id.
CONSOLE_KEYS = ("output_root", "strict", "verbose")
#: Keys added after runs were stored, with the value every run before them had: a run's id hashes
#: such a key only where it differs from that value, so that adding a key renames no stored run
#: (a stored config.yaml without it reads as that value too).
ADDED_KEYS = {
    ("robot", "torque_limit"): Robot.torque_limit,
    ("scenario", "obstacles"): [],
    ("objective", "margin"): 0.05,
    ("objective", "torque_limit"): None,
    ("objective", "tasks"): [],
    ("objective", "decays"): None,
}


SECTIONS = {
    "robot": RobotConf,
    "surface": SurfaceConf,
    "model": ModelConf,
    "scenario": ScenarioConf,
    "objective": ObjectiveConf,
    "basis": BasisConf,
    "planner": PlannerConf,
}


def register_configs() -> None:
    """The schema, an option of the ``surface`` and ``robot`` groups per entry of the model registries,
    and one of the ``objective`` group per secondary task, with its decay rate."""
    store = ConfigStore.instance()
    store.store(name="slipplan_schema", node=SlipplanConf)
    for name, surface in SURFACES.items():
        store.store(group="surface", name=name, node=SurfaceConf(**asdict(surface)))
    for name, robot in ROBOTS.items():
        store.store(group="robot", name=name, node=RobotConf(**asdict(robot)))
    for name, decay1 in DECAY1.items():
        store.store(group="objective", name=name, node=ObjectiveConf(Objective[name], decay1))


@dataclass(frozen=True, eq=False)
class RunSpec:
    """Everything one planning run needs, in the planner's own types (compared by identity)."""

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
    try:
        data = OmegaConf.to_container(cfg, resolve=True, enum_to_str=True)
    except OmegaConfBaseException as err:
        raise ConfigError(f"{getattr(err, 'full_key', '') or 'config'}: {err.msg}") from None
    data.pop("hydra", None)
    for key in CONSOLE_KEYS:
        data.pop(key, None)
    return data


def run_id(cfg: DictConfig) -> str:
    """Readable and stable: <experiment|run>-<surface>-<objective>-p<order>-<hash of the resolved config>."""
    return run_id_of(run_config(cfg))


def run_id_of(data: dict) -> str:
    """:func:`run_id` of a resolved run config given as plain data (:data:`ADDED_KEYS` at their value
    left out of the hash)."""
    hashed = {k: dict(v) if isinstance(v, dict) else v for k, v in data.items()}
    for (section, key), value in ADDED_KEYS.items():
        if key in (hashed.get(section) or {}) and hashed[section][key] == value:
            del hashed[section][key]
    digest = hashlib.sha256(json.dumps(hashed, sort_keys=True).encode()).hexdigest()[:10]
    head = data["experiment"] or "run"
    return f"{head}-{data['surface']['name']}-{data['objective']['name']}-p{data['basis']['order']}-{digest}"


def unknown_keys(data: dict) -> list[str]:
    """Dotted keys of ``data`` that the schema does not have (added with ``+key=...``: nothing reads them)."""
    found = [key for key in data if key not in {f.name for f in fields(SlipplanConf)}]
    for section, schema in SECTIONS.items():
        names = {f.name for f in fields(schema)}
        found += [f"{section}.{key}" for key in data.get(section) or {} if key not in names]
    return found


def to_run_spec(cfg: DictConfig) -> RunSpec:
    """Validate ``cfg`` and convert it; raises :class:`ConfigError` naming the key."""
    return spec_of(run_config(cfg))


def spec_of(d: dict) -> RunSpec:
    """Validate a resolved run config given as plain data (a sweep index's) and convert it."""
    extra = unknown_keys(d)
    require(not extra, extra[0] if extra else "", "no such setting (added with '+'?); nothing would read it")
    check("n_output", d["n_output"])
    problem, options = planning_problem(d), planner_options(d)
    validate(problem, options)
    names = (d["experiment"], problem.model.surface.name, d["scenario"]["name"], d["objective"]["name"])
    return RunSpec(run_id_of(d), *names, problem, options, d["n_output"], d)


def planner_options(d: dict) -> PlannerOptions:
    """The ``planner`` section of ``d``: each key is a field of PlannerOptions or of IntegratorOptions."""
    pl = d["planner"]
    require(isinstance(pl["decay"], list) and len(pl["decay"]) == 2, "planner.decay", "needs [g0, g1]")
    gamma0, gamma1 = pl["decay"]
    gamma1 = check("objective.decay1", d["objective"]["decay1"]) if gamma1 is None else gamma1
    simulation = {f.name: pl[f.name] for f in fields(IntegratorOptions)}
    simulation["fallback"] = None if pl["fallback"] == "none" else pl["fallback"]
    own = {f.name: pl[f.name] for f in fields(PlannerOptions) if f.name not in ("decay", "simulation")}
    return PlannerOptions(decay=(gamma0, gamma1), simulation=IntegratorOptions(**simulation), **own)
