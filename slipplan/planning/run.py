"""The bookkeeping every planning method shares: simulations, history, the best iterates, the budget.

A method (:mod:`slipplan.planning.methods`) owns only its update rule; it evaluates iterates with
:func:`evaluate`, logs them with :func:`record`, asks :meth:`Run.at_target` what to do once the
primary task is met, and ends with :meth:`Run.ending`.
"""

from __future__ import annotations

import logging
import time
from dataclasses import dataclass, field

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.constraint import Check
from slipplan.planning.objectives import SecondaryTask, constraint_tasks
from slipplan.planning.problem import Iteration, PlannerOptions, PlanningProblem, Status
from slipplan.planning.stack import TaskStack
from slipplan.simulation.simulate import IntegratorOptions, SimulationResult, simulate

log = logging.getLogger("slipplan.planning")

#: How a method's loop ended: (status, the secondary phase's status or None, what happened in words).
Ending = tuple[Status, Status | None, str]


@dataclass
class Point:
    """An evaluated iterate: lambda, its simulation, y(T), 0e, |0e|, 1K and 1J."""

    lam: np.ndarray
    sim: SimulationResult
    y: np.ndarray
    e0: np.ndarray
    err: float
    value: float
    j1: np.ndarray | None
    rows: list | None = None  # a stack's (iK, iJ) per task, in priority order
    checks: list[Check] = field(default_factory=list)  # the constraint tasks' checks of this iterate

    @property
    def feasible(self) -> bool:
        """Every constraint task holds at this iterate's steps and samples."""
        return all(c.met for c in self.checks)

    def meets(self, tol: float) -> bool:
        """|0e| < tol and every constraint task holds: the primary task is met."""
        return self.err < tol and self.feasible


@dataclass
class Run:
    """The state of one run; ``closest`` and ``met`` are (lambda, |0e|, y, k) or None."""

    problem: PlanningProblem
    options: PlannerOptions
    deadline: float  # a time.perf_counter() value (inf: no time budget)
    history: list[Iteration] = field(default_factory=list)
    closest: tuple | None = None  # the iterate with the smallest |0e|
    met: tuple | None = None  # the iterate returned when the primary task is met
    n_fallbacks: int = 0
    max_simulation_s: float = 0.0
    secondary_phase: bool = False  # the run goes on after the primary task is met (stop_rule=secondary)
    n_secondary: int = 0  # iterations of the secondary phase so far
    previous_value: float | None = None  # 1K at the previous iterate of the secondary phase
    warm_start: str = ""
    optimality: float = np.nan
    iteration_options: IntegratorOptions | None = None  # the iterations' tolerances, if not the options'
    p: np.ndarray = field(init=False)  # the model's packed parameters

    def __post_init__(self) -> None:
        self.p = self.problem.model.pack()

    def simulate(self, k: int, lam: np.ndarray, n_output: int = 0, options=None) -> SimulationResult:
        """An iteration's simulation (in the run's budget), or the returned plan's (n_output > 0)."""
        p = self.problem
        if options is None:
            options = self.iteration_options or self.options.simulation
        sim = simulate(
            p.model,
            p.basis,
            lam,
            p.x0,
            n_output=n_output,
            sensitivity=n_output == 0,
            options=options,
            deadline=None if n_output else self.deadline,
            samples=0 if n_output else getattr(p.task, "samples", 0),
        )
        self.max_simulation_s = max(self.max_simulation_s, sim.wall_s)
        if "LSODA stalled" in sim.message:
            log.info("iteration %d: %s", k, sim.message)
        if sim.fallback_from is not None:
            self.n_fallbacks += 1
            log.warning(
                "iteration %d: %s; fell back to %s (%s)", k, sim.fallback_from, sim.method, sim.status.name
            )
        return sim

    def consider(self, lam, err, y, k) -> None:
        if self.closest is None or err < self.closest[1]:
            self.closest = (lam.copy(), err, y, k)

    def at_target(self, point: Point, k: int) -> Ending | None:
        """At an iterate with |0e| < tol: how the run ends there (None: the secondary phase goes on)."""
        self.met = (point.lam.copy(), point.err, point.y, k)
        options, previous = self.options, self.previous_value
        if not self.secondary_phase:
            return self.ending(Status.converged, "")
        if self.n_secondary >= options.secondary_max_iter:
            return self.ending(Status.max_iterations, f"{self.n_secondary} secondary iterations.")
        if previous is not None and previous - point.value < options.secondary_rtol * abs(previous):
            return self.ending(Status.converged, "")
        self.n_secondary, self.previous_value = self.n_secondary + 1, point.value
        return None

    def ending(self, reason: Status, detail: str) -> Ending:
        """(status, secondary status, detail); once the primary task is met, a failure ends its phase."""
        if self.met is not None and not self.secondary_phase:
            return Status.converged, None, detail
        if self.met is not None and reason is Status.max_iterations:
            ended = f"The secondary phase ended at planner.secondary_max_iter: {detail}"
            return Status.converged, reason, ended.strip()
        if self.met is not None and reason is not Status.converged:
            return Status.converged, reason, f"The secondary phase ended: {reason.value} {detail}".strip()
        if self.met is not None:
            return Status.converged, Status.converged, detail
        return reason, None, detail

    def over_budget(self) -> bool:
        return time.perf_counter() > self.deadline

    def absorb(self, other: Run) -> None:
        """Take over another run's history and counters (a warm start's)."""
        self.history += other.history
        self.n_fallbacks += other.n_fallbacks
        self.max_simulation_s = max(self.max_simulation_s, other.max_simulation_s)


def evaluate(run: Run, k: int, lam: np.ndarray, task: SecondaryTask | None) -> Point | SimulationResult:
    """The iterate at ``lam``, or the failed simulation."""
    sim = run.simulate(k, lam)
    if not sim.success:
        return sim
    y = output(sim.x_final, run.p)
    e0 = y - run.problem.target
    basis = run.problem.basis
    value, j1 = (np.nan, None) if task is None else task.value_and_jacobian(sim, basis, lam)
    rows = task.rows(sim, basis, lam) if isinstance(task, TaskStack) else None
    rows = [(value, j1)] if rows is None and hasattr(task, "check") else rows  # Eq. 23's form
    checks = [t.check(sim, basis, lam) for t in constraint_tasks(run.problem.task)]
    return Point(lam, sim, y, e0, float(np.linalg.norm(e0)), float(value), j1, rows, checks)


def record(run: Run, k, err, value, step_norm, cond, sim, t_iter) -> Iteration:
    """Append iteration ``k`` to the run's history and log it."""
    it = Iteration(k, err, float(value), step_norm, cond, sim.n_steps, time.perf_counter() - t_iter)
    run.history.append(it)
    log.info(
        "k=%3d |0e|=%.3e 1K=%.6g |dlam|=%.3e cond(0G)=%.3g steps=%d %.3fs",
        it.k,
        it.error_norm,
        it.secondary_value,
        it.step_norm,
        it.cond_G,
        it.n_steps,
        it.wall_s,
    )
    return it
