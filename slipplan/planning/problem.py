"""What a planning run is asked and what it returns (Sect. 3): the problem, the options, the result.

The methods that solve a problem are in :mod:`slipplan.planning.methods`; :func:`slipplan.planning.planner`
runs one of them.  Every type here is plain data.
"""

from __future__ import annotations

import dataclasses
import enum
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.params import SlipModel
from slipplan.planning.methods import METHODS
from slipplan.planning.objectives import SecondaryTask, constraint_tasks
from slipplan.simulation.options import IntegratorOptions
from slipplan.validation import InvalidValue, check, check_each, require

if TYPE_CHECKING:  # an annotation only: planning's data needs no simulator
    from slipplan.simulation.simulate import SimulationResult

STOP_RULES = ("first", "secondary")
N_OUTPUT = 401  # samples of the returned plan's trajectory (config key n_output)


class Status(enum.Enum):
    """Outcome of a planning run (or of its secondary phase); each value is its message."""

    converged = "Converged: |y(T) - y_d| < tol, also with the plan re-simulated at a 100x tighter tolerance."
    max_iterations = "Reached planner.max_iter before |y(T) - y_d| < tol."
    singular = "The mobility matrix 0G = 0J 0J^T is singular; try another lambda0 or a larger basis.order."
    integrator_failure = "The integrator failed; tighten planner.rtol/atol or check the start state."
    diverged = "The error or lambda grew without bound."
    time_limit = "The run used its time budget planner.max_run_s before it ended; raise it."
    infeasible = "The target is out of reach: no plan in this basis gets there."
    not_optimal = (
        "The target is met, but the optimizer's first-order optimality measure stayed above its "
        "tolerance; raise planner.optimizer_max_iter or planner.optimality_tol."
    )
    constraint_unmet = (
        "The plan reaches the target, but re-simulated at a 100x tighter tolerance it breaks a "
        "constraint task at an integrator step: raise planner.max_iter, or relax objective.margin "
        "or objective.torque_limit."
    )
    unverified = (
        "The iteration met |y(T) - y_d| < tol, but the plan re-simulated at a 100x tighter tolerance "
        "misses it: the integration error decided; tighten planner.rtol and planner.atol."
    )


@dataclass(frozen=True)
class PlannerOptions:
    """How the iteration runs and stops; each field is the config key ``planner.<field>``.

    stop_rule : "first" stops at the first |0e| < tol (the paper's rule);
        "secondary" keeps iterating Eq. 47 while |0e| < tol until the secondary
        value's relative decrease per iteration is below ``secondary_rtol``
        (or ``secondary_max_iter`` extra iterations).
    max_run_s : the run's wall-clock budget, checked before every simulation; None (the default):
        none, so that the outcome does not depend on the machine's speed (the step, iteration and
        simulation budgets bound every run).
    method : a name of :data:`slipplan.planning.methods.METHODS`; "ecsa" iterates Eqs. 46/47 with
        the fixed decay rates (the paper's), "robust" is Levenberg-Marquardt on the same endpoint
        map (``damping0``, ``damping_factor``, ``damping_max``, ``trust_radius``), "optimal"
        minimises the secondary objective on the target (``optimality_tol``,
        ``optimizer_max_iter``); each module's docstring says how.
    simulation : the tolerances and budgets of every simulation (``planner.rtol`` ... in the config).
    decay : (gamma0, gamma1) of Eqs. 46/47; gamma1 None (the default, the config's null): the
        problem's task's own, ``task.decay`` (the paper's: 0.01 energy, 2.5 slip; 0 without a
        task), as the config's ``objective.decay1`` gives it; a gamma1 of 0 ignores the task.
    """

    decay: tuple[float, float | None] = (0.5, None)
    tol: float = 1e-4
    max_iter: int = 200
    stop_rule: str = "first"
    secondary_rtol: float = 1e-3
    secondary_max_iter: int = 500
    max_run_s: float | None = None
    method: str = "ecsa"
    damping0: float = 1e-3
    damping_factor: float = 10.0
    damping_max: float = 1e8
    trust_radius: float = 1.0
    optimality_tol: float = 1e-4
    optimizer_max_iter: int = 500
    simulation: IntegratorOptions = IntegratorOptions()

    def __post_init__(self) -> None:
        if self.stop_rule not in STOP_RULES:
            raise InvalidValue(f"planner.stop_rule: must be one of {STOP_RULES}, got {self.stop_rule!r}")
        require(len(self.decay) == 2, "planner.decay", f"needs [gamma0, gamma1], got {self.decay!r}")
        check("planner.decay[0]", self.decay[0])
        if self.decay[1] is not None:
            check("planner.decay[1]", self.decay[1])
        for key in ("tol", "max_iter", "secondary_rtol", "secondary_max_iter"):
            check(f"planner.{key}", getattr(self, key))
        if self.max_run_s is not None:
            check("planner.max_run_s", self.max_run_s)
        robust_and_optimal = ("damping0", "damping_factor", "damping_max", "trust_radius", "optimality_tol")
        for key in (*robust_and_optimal, "optimizer_max_iter"):
            check(f"planner.{key}", getattr(self, key))

    def for_task(self, task: SecondaryTask | None) -> PlannerOptions:
        """These options with gamma1 = ``task.decay`` (0 without a task) if ``decay[1]`` is None."""
        if self.decay[1] is not None:
            return self
        return dataclasses.replace(self, decay=(self.decay[0], 0.0 if task is None else task.decay))


@dataclass(frozen=True, eq=False)
class PlanningProblem:
    """Drive y = (x, y, theta) from k(x0) to ``target`` at time T (Sect. 3).

    Compared by identity (it holds arrays).
    """

    model: SlipModel
    x0: np.ndarray
    target: np.ndarray
    basis: FourierBasis
    lambda0: np.ndarray
    task: SecondaryTask | None = None

    def __post_init__(self) -> None:
        check_each("scenario.start_pose", [self.x0[0], self.x0[1], self.x0[2]], size=3)
        check_each("scenario.start_velocity", list(self.x0[5:]), size=5)
        check_each("scenario.target", list(self.target), size=3)
        self.basis.check(self.lambda0)
        check_each("basis.lambda0", list(self.lambda0))


@dataclass
class Iteration:
    """One simulation with sensitivities: the iterate's errors and the step taken from it."""

    k: int
    error_norm: float
    secondary_value: float
    step_norm: float
    cond_G: float
    n_steps: int
    wall_s: float
    accepted: bool = True  # robust: False for a trial step that was rejected
    damping: float = np.nan  # robust: the mu of the step taken from this iterate
    optimality: float = np.nan  # optimal: the optimizer's first-order optimality measure


@dataclass
class PlanResult:
    status: Status
    lam: np.ndarray
    iterations: int
    final_error: float  # |y(T) - y_d| of the stored trajectory (the iterate's, without one)
    y_final: np.ndarray  # y(T) of the stored trajectory (the iterate's, without one)
    log: list[Iteration]
    trajectory: SimulationResult | None
    wall_s: float
    secondary_status: Status | None = None  # why the secondary phase ended (None: no such phase)
    detail: str = ""  # what happened, in words: the iteration, the integrator's message, ...
    n_fallbacks: int = 0  # simulations that needed the fallback integrator
    max_simulation_s: float = 0.0
    warm_start: str = ""  # optimal: where the optimizer started
    optimality: float = np.nan  # optimal: the optimizer's measure at the returned plan
    iterate_error: float = np.nan  # |0e| of the returned iterate in its own simulation
    checks: list = dataclasses.field(default_factory=list)  # the constraint tasks' Checks of the stored plan
    peak_torque: float = np.nan  # max |u_i| of the stored plan [N m]
    min_clearance: float = np.nan  # min d(t) over the stored trajectory's steps [m]; NaN without discs

    @property
    def converged(self) -> bool:
        return self.status is Status.converged

    @property
    def message(self) -> str:
        return f"{self.status.value} {self.detail}".strip()


def validate(problem: PlanningProblem, options: PlannerOptions) -> None:
    """:class:`InvalidValue` naming the key if ``options`` cannot run on ``problem``."""
    if options.method not in METHODS:
        raise InvalidValue(f"planner.method: must be one of {tuple(METHODS)}, got {options.method!r}")
    require(
        not METHODS[options.method].NEEDS_TASK or problem.task is not None,
        "planner.method",
        f"{options.method!r} needs a secondary objective: objective=energy or objective=slip",
    )
    kept = [t.name for t in constraint_tasks(problem.task)]
    require(
        not kept or options.decay[1] != 0 or options.method == "optimal",  # optimal: inequalities
        "planner.decay",
        f"gamma1 = 0 ignores the secondary task, so its {' and '.join(kept)} constraint could not be met"
        f" (a paper experiment's preset sets it): give planner.decay=[{options.decay[0]:g},null] for"
        " the task's own rate",
    )
