"""The allowed value of every setting, in one table keyed by its dotted config key.

The core's own dataclasses (:class:`~slipplan.model.robot.Robot`,
:class:`~slipplan.model.params.SlipModel`, :class:`~slipplan.planning.problem.PlannerOptions`, ...)
check their fields against :data:`LIMITS`, and the Hydra layer reports the same
error under the same key, so a value is accepted or rejected in one place only.
The bounds are generous physical or numerical limits: inside them every run
ends with a status (the integrator and the planner have work and time budgets),
outside them a run would hang, overflow or mean nothing.
A plug-in variant declares its own settings' bounds next to its settings (a tracking
controller's ``BOUNDS``, config keys ``controller.<field>``) and checks them with
:func:`check_fields`, so that adding a variant edits no table here.
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Iterable
from dataclasses import dataclass


class InvalidValue(ValueError):
    """A setting outside its allowed range; the message starts with its dotted key."""


@dataclass(frozen=True)
class Interval:
    """lo <= v <= hi (or < where open), finite; ``integer`` asks for a whole number."""

    lo: float
    hi: float
    lo_open: bool = False
    hi_open: bool = False
    integer: bool = False

    def contains(self, v: float) -> bool:
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
            return False
        if self.integer and float(v) != int(v):
            return False
        above = v > self.lo if self.lo_open else v >= self.lo
        below = v < self.hi if self.hi_open else v <= self.hi
        return above and below

    def __str__(self) -> str:
        kind = "an integer" if self.integer else "a finite number"
        left, right = "(" if self.lo_open else "[", ")" if self.hi_open else "]"
        return f"{kind} in {left}{self.lo:g}, {self.hi:g}{right}"


POSITIVE_SMALL = Interval(0.0, 1.0, lo_open=True, hi_open=True)

#: Every bounded setting: the single source of the allowed values.
LIMITS: dict[str, Interval] = {
    "robot.half_axle": Interval(1e-3, 10.0),  # m
    "robot.wheel_radius": Interval(1e-3, 10.0),  # m
    "robot.mass": Interval(1e-2, 1e4),  # kg
    "robot.inertia": Interval(1e-4, 1e4),  # kg m^2
    "robot.wheel_inertia": Interval(1e-6, 1e2),  # kg m^2
    "robot.torque_limit": Interval(0.0, 1e4, lo_open=True),  # N m, each wheel's motor
    "surface.c1": Interval(0.0, 10.0, lo_open=True),
    "surface.c2": Interval(0.0, 1e3, lo_open=True),
    "surface.c3": Interval(0.0, 10.0),
    "model.wheel_load": Interval(0.0, 1e4, lo_open=True),  # N
    "model.wheel_load_split": Interval(0.05, 0.95),  # share of the normal force on wheel 1
    "model.lateral_attenuation": Interval(0.0, 1.0, lo_open=True),  # k_s
    "model.c4": Interval(0.0, 1.0),  # s/m (the paper: 0.02-0.04)
    "model.c5": Interval(0.0, 1e-3),  # 1/N^2, and c5 F_Z^2 < 1
    "model.contact_speed_eps": Interval(1e-12, 1e-3),  # m/s
    "model.energy_weight": Interval(0.0, 1e6, lo_open=True),
    "scenario.T": Interval(0.0, 1e3, lo_open=True),  # s
    "scenario.start_pose": Interval(-1e4, 1e4),  # m, m, rad
    "scenario.start_velocity": Interval(-1e2, 1e2),  # m/s
    "scenario.target": Interval(-1e4, 1e4),  # m, m, rad
    "scenario.obstacles.x": Interval(-1e4, 1e4),  # m, a disc's centre
    "scenario.obstacles.y": Interval(-1e4, 1e4),  # m
    "scenario.obstacles.r": Interval(0.0, 1e3, lo_open=True),  # m, footprint included
    "objective.margin": Interval(0.0, 1e2),  # m, the clearance the obstacle task keeps
    "objective.torque_limit": Interval(0.0, 1e4, lo_open=True),  # N m, |u_i| the torque task keeps
    "objective.decays": Interval(0.0, 10.0),  # a stack's rate per task (planner.decay[1] scales them)
    "basis.order": Interval(0, 20, integer=True),
    "basis.lambda0": Interval(-1e4, 1e4),  # N m
    "planner.decay[0]": Interval(0.0, 1.0, lo_open=True),  # gamma0: <= 1 never overshoots (Eq. 13)
    "planner.decay[1]": Interval(0.0, 10.0),  # gamma1 (the paper's largest: 2.5)
    "planner.tol": Interval(1e-10, 1.0),
    "planner.max_iter": Interval(1, 1e5, integer=True),
    "planner.secondary_rtol": POSITIVE_SMALL,
    "planner.secondary_max_iter": Interval(0, 1e5, integer=True),
    "planner.rtol": Interval(1e-13, 1e-2),
    "planner.atol": Interval(1e-16, 1e-2),
    "planner.max_steps": Interval(1, 1e7, integer=True),
    "planner.max_simulation_s": Interval(0.0, 3600.0, lo_open=True),
    "planner.max_run_s": Interval(0.0, 1e6, lo_open=True),
    "planner.damping0": Interval(1e-12, 1e3),  # robust: initial mu / (trace(0G) / 3)
    "planner.damping_factor": Interval(1.5, 1e3),  # robust: mu grows by it on a rejected step
    "planner.damping_max": Interval(1.0, 1e16),  # robust: beyond it no step reduces |0e|: infeasible
    "planner.trust_radius": Interval(1e-3, 1e3),  # robust: |dlambda| <= trust_radius max(|lambda|, 1)
    "planner.optimality_tol": Interval(1e-12, 1.0),  # optimal: relative to the gradient at the warm start
    "planner.optimizer_max_iter": Interval(1, 1e5, integer=True),  # optimal
    "n_output": Interval(2, 1e5, integer=True),
    # closed-loop tracking (slipplan.tracking)
    "tracking.sample_period": Interval(1e-4, 10.0),  # s; it must also divide T
    "tracking.position_noise": Interval(0.0, 10.0),  # m
    "tracking.heading_noise": Interval(0.0, 3.2),  # rad
    "tracking.seed": Interval(0, 2**32 - 1, integer=True),
    "tracking.delay_samples": Interval(0, 1, integer=True),
    "tracking.trials": Interval(1, 100, integer=True),  # trials of a controller that learns across them
    "matrix.trials": Interval(1, 100, integer=True),
    "tracking.torque_limit": Interval(0.0, 1e4, lo_open=True),  # N m
    "tracking.dead_reckoning_sigma": Interval(0.0, 10.0, lo_open=True),  # m per sample
    "tracking.slip_guard": Interval(0.0, 2.0, lo_open=True),  # a slip ratio: |s| <= 2 (traction.py)
    "truth.mass_factor": Interval(0.1, 10.0),
    "truth.c1_factor": Interval(0.1, 10.0),
    # a tracking controller's settings (controller.<field>): its module's BOUNDS
}
LIMITS["objective.decay1"] = LIMITS["planner.decay[1]"]  # the objective's own gamma1 (planner.decay[1] null)
LIMITS["basis.lambda0_head"] = LIMITS["basis.lambda0_tail"] = LIMITS["basis.lambda0"]
# a closed loop's true model: the same ranges as the model's own
LIMITS.update(
    {
        f"truth.{k}": LIMITS[f"model.{k}"]
        for k in ("lateral_attenuation", "wheel_load_split", "contact_speed_eps")
    }
)


def check(key: str, value, interval: Interval | None = None):
    """``value`` if it lies in ``interval`` (by default ``LIMITS[key]``), else :class:`InvalidValue`
    naming ``key`` and the range."""
    interval = LIMITS[key] if interval is None else interval
    if not interval.contains(value):
        raise InvalidValue(f"{key}: must be {interval}, got {value!r}")
    return value


def check_fields(section: str, settings, bounds: dict[str, Interval]) -> None:
    """Every field of ``settings`` named in ``bounds`` inside its interval, an error naming
    ``section.<field>`` (the key the user typed) otherwise."""
    for name, interval in bounds.items():
        check(f"{section}.{name}", getattr(settings, name), interval)


def check_each(key: str, values: Iterable, size: int | None = None) -> list:
    """Every entry of ``values`` in ``LIMITS[key]`` (and exactly ``size`` of them, if given)."""
    try:
        values = list(values)
    except TypeError:
        raise InvalidValue(f"{key}: must be a list, got {values!r}") from None
    if size is not None and len(values) != size:
        raise InvalidValue(f"{key}: needs {size} entries, got {len(values)}")
    for i, v in enumerate(values):
        if not LIMITS[key].contains(v):
            raise InvalidValue(f"{key}[{i}]: must be {LIMITS[key]}, got {v!r}")
    return values


def require(ok: bool, key: str, message: str) -> None:
    """:class:`InvalidValue` ``key: message`` unless ``ok`` (for checks across fields)."""
    if not ok:
        raise InvalidValue(f"{key}: {message}")
