"""Secondary tasks 1S of the task-priority planner (Eqs. 36-44).

A task is a small object with a name and ``value_and_jacobian``: its task map
1K(lambda) (a scalar) and the row 1J(lambda) = d 1K / d lambda, computed from a
simulation with sensitivities, and ``decay``, its decay rate gamma1 of Eq. 47 by
default: the paper's value for the task (Table 3), which the planner uses when
``PlannerOptions.decay[1]`` is None and the config's ``objective=<name>`` brings as
``objective.decay1`` (:data:`DECAY1`).  A new task is a new class of this interface: the obstacle
task (:mod:`slipplan.planning.obstacles`) and the torque limit (:mod:`slipplan.planning.torque`)
are, and a :class:`~slipplan.planning.stack.TaskStack` runs several in priority order (Eq. 23).
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Protocol

import numpy as np

from slipplan.model.params import ENERGY_WEIGHT
from slipplan.planning.obstacles import ObstacleTask
from slipplan.planning.stack import TaskStack
from slipplan.planning.torque import TorqueLimitTask
from slipplan.validation import InvalidValue

if TYPE_CHECKING:  # annotations only: the tasks need neither the basis' kernels nor the simulator
    from slipplan.model.basis import FourierBasis
    from slipplan.simulation.simulate import SimulationResult

#: The single tasks (``objective=<name>``) and, last, the stack of several (``objective=stack``).
TASKS = ("none", "energy", "slip", "obstacles", "torque_limit")
OBJECTIVES = (*TASKS, "stack")


class SecondaryTask(Protocol):
    name: str
    decay: float  # gamma1 of Eq. 47 when the planner's options give none

    def value_and_jacobian(
        self, sim: SimulationResult, basis: FourierBasis, lam: np.ndarray
    ) -> tuple[float, np.ndarray]:
        """1K(lambda) and 1J(lambda), shapes () and (s,)."""
        ...


class EnergyTask:
    """1S_en: 1/2 int u^T Gamma u dt = 1/2 lambda^T Q lambda (Eqs. 36, 38, 44).

    ``weight`` is the diagonal of Gamma; its default is the model's (``SlipModel.energy_weight``,
    config key ``model.energy_weight``): give a model with another Gamma its own,
    ``EnergyTask(model.energy_weight)``, so that the task minimises the integral the run reports.
    """

    name = "energy"
    decay = 0.01  # gamma1 of Table 3 case 1(a)

    def __init__(self, weight: tuple[float, float] = ENERGY_WEIGHT) -> None:
        self.weight = tuple(weight)

    def value_and_jacobian(self, sim, basis, lam):
        q = basis.gram(self.weight)
        return 0.5 * float(lam @ q @ lam), q @ lam

    def hessian(self, basis: FourierBasis):
        """d^2 1K / d lambda^2 = Q, constant: the map lambda -> Q the optimal method can use."""
        q = basis.gram(self.weight)
        return lambda lam: q


class SlipTask:
    """1S_slip: int (x2)^T A^T(x1) A(x1) x2 dt, Jacobian int dH/dx J dt (Eqs. 37, 39, 44)."""

    name = "slip"
    decay = 2.5  # gamma1 of Table 3 cases 2(a), 2(b)

    def value_and_jacobian(self, sim, basis, lam):
        if sim.slip_jacobian is None:
            raise ValueError("the slip task needs a simulation with sensitivities")
        return sim.integrals["slip_int"], sim.slip_jacobian


#: gamma1 of each objective when the planner's options give none: the config's ``objective.decay1``.
DECAY1 = {
    "none": 0.0,
    EnergyTask.name: EnergyTask.decay,
    SlipTask.name: SlipTask.decay,
    ObstacleTask.name: ObstacleTask.decay,
    TorqueLimitTask.name: TorqueLimitTask.decay,
    TaskStack.name: TaskStack.decay,
}


def make_task(
    name: str,
    energy_weight: tuple[float, float] = ENERGY_WEIGHT,
    *,
    obstacles=(),
    margin: float = 0.05,
    torque_limit: float = 3.0,
    tasks=(),
    decays=None,
) -> SecondaryTask | None:
    """The task called ``name`` (one of :data:`OBJECTIVES`); ``energy_weight`` is the model's Gamma.

    ``obstacles`` and ``margin`` are the obstacle task's, ``torque_limit`` the torque task's, and
    ``tasks`` (names of :data:`TASKS` but "none") with ``decays`` a stack's, in priority order."""
    if name == "stack":
        settings = (energy_weight, obstacles, margin, torque_limit)
        return TaskStack([_single(t, *settings, key="objective.tasks") for t in tasks], decays)
    return _single(name, energy_weight, obstacles, margin, torque_limit, key="objective.name")


def _single(name, energy_weight, obstacles, margin, torque_limit, key):
    if name == "none" and key == "objective.name":
        return None
    if name == "energy":
        return EnergyTask(energy_weight)
    if name == "slip":
        return SlipTask()
    if name == "obstacles":
        return ObstacleTask(obstacles, margin)
    if name == "torque_limit":
        return TorqueLimitTask(torque_limit)
    allowed = OBJECTIVES if key == "objective.name" else TASKS[1:]
    raise InvalidValue(f"{key}: must be one of {allowed}, got {name!r}")


def constraint_tasks(task) -> list:
    """The tasks of ``task`` (itself, or a stack's members) that a plan must meet: those with ``check``."""
    members = getattr(task, "tasks", [task] if task is not None else [])
    return [t for t in members if hasattr(t, "check")]
