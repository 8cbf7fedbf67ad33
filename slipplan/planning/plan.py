"""The ECSA Jacobian motion planner with task priority (Sect. 3, Eqs. 43-47).

    lambda_{k+1} = lambda_k - g0 0J^T 0G^-1 0e - g1 0P 1J^T 1G^-1 1e      (Eq. 47)

with 0J = C(T) J(T) (Eq. 43, 45), 0G = 0J 0J^T, 0P = I - 0J# 0J, 1G = 1J 1J^T and
1e = 1K.  Without a secondary task it is Eq. 46.  The loop never raises on a
numerical failure and never runs past its time budget: the result's status
says what happened, and a run that does not converge returns the iterate with
the smallest primary error it reached.
"""

from __future__ import annotations

import dataclasses
import enum
import logging
import time
from dataclasses import dataclass, field

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import output, output_matrix
from slipplan.model.params import SlipModel
from slipplan.planning.methods.optimal import EvaluationFailed, minimise_on_target
from slipplan.planning.objectives import SecondaryTask
from slipplan.planning.reachability import out_of_reach
from slipplan.simulation.simulate import IntegratorOptions, SimulationResult, simulate
from slipplan.validation import InvalidValue, check, check_each, require

log = logging.getLogger("slipplan.planning.plan")

STOP_RULES = ("first", "secondary")
METHODS = ("ecsa", "robust", "optimal")
DIVERGENCE_FACTOR = 1e3  # an error this many times the initial one counts as divergence
LAMBDA_GROWTH = 1e3  # |lambda| this many times max(|lambda0|, 1) counts as divergence
SINGULAR_COND = 1e12  # condition number of the mobility matrix 0G treated as singular


class Status(enum.Enum):
    """Outcome of a planning run (or of its secondary phase); each value is its message."""

    converged = "Converged: |y(T) - y_d| < tol."
    max_iterations = (
        "Reached max_iter before |y(T) - y_d| < tol; raise planner.max_iter or lower planner.decay."
    )
    singular = "The mobility matrix 0G = 0J 0J^T is singular; try another lambda0 or a larger basis.order."
    integrator_failure = "The integrator failed; tighten planner.rtol/atol or check the start state."
    diverged = "The error or lambda grew without bound; lower planner.decay (gamma0)."
    time_limit = "The run used its time budget planner.max_run_s before it ended; raise it."
    infeasible = "The target is out of reach: no plan in this basis gets there."
    not_optimal = (
        "The target is met, but the optimizer's first-order optimality measure stayed above its "
        "tolerance; raise planner.optimizer_max_iter or planner.optimality_tol."
    )


@dataclass(frozen=True)
class PlannerOptions:
    """How the iteration runs and stops.

    stop_rule : "first" stops at the first |0e| < tol (the paper's rule);
        "secondary" keeps iterating Eq. 47 while |0e| < tol until the secondary
        value's relative decrease per iteration is below ``secondary_rtol``
        (or ``secondary_max_iter`` extra iterations).
    max_wall_s : the run's wall-clock budget, checked before every simulation.
    method : "ecsa" iterates Eqs. 46/47 with the fixed decay rates (the paper's);
        "robust" is Levenberg-Marquardt on the same endpoint map: a step
        lambda -= 0J^T (0G + mu I)^-1 0e is accepted only if |0e| does not grow,
        mu = damping * trace(0G)/3 shrinks by ``damping_factor`` after an accepted
        step and grows by it after a rejected one; past ``damping_max`` the run
        ends ``infeasible``.  The secondary task's step goes through the damped
        null-space projector I - 0J^T (0G + mu I)^-1 0J and is dropped from a
        rejected trial first.  "optimal" minimises the secondary objective subject
        to y(T) = y_d (:mod:`slipplan.planning.methods.optimal`), warm-started from this config's
        ECSA plan under stop_rule "first" (robust's if ECSA fails); it converges
        when a re-simulation meets ``tol`` and the optimizer's optimality measure
        is at most ``optimality_tol`` times the objective's gradient (inf-norm)
        at the warm start, within ``optimizer_max_iter`` iterations.
    """

    decay: tuple[float, float] = (0.5, 0.0)
    tol: float = 1e-4
    max_iter: int = 200
    stop_rule: str = "first"
    secondary_rtol: float = 1e-3
    secondary_max_iter: int = 500
    max_wall_s: float = 60.0
    method: str = "ecsa"
    damping0: float = 1e-3
    damping_factor: float = 10.0
    damping_max: float = 1e8
    optimality_tol: float = 1e-4
    optimizer_max_iter: int = 500
    integrator: IntegratorOptions = IntegratorOptions()

    def __post_init__(self) -> None:
        if self.stop_rule not in STOP_RULES:
            raise InvalidValue(f"planner.stop_rule: must be one of {STOP_RULES}, got {self.stop_rule!r}")
        require(len(self.decay) == 2, "planner.decay", f"needs [gamma0, gamma1], got {self.decay!r}")
        check("planner.decay0", self.decay[0])
        check("planner.decay1", self.decay[1])
        for key in ("tol", "max_iter", "secondary_rtol", "secondary_max_iter"):
            check(f"planner.{key}", getattr(self, key))
        check("planner.max_run_s", self.max_wall_s)
        if self.method not in METHODS:
            raise InvalidValue(f"planner.method: must be one of {METHODS}, got {self.method!r}")
        for key in ("damping0", "damping_factor", "damping_max", "optimality_tol", "optimizer_max_iter"):
            check(f"planner.{key}", getattr(self, key))


@dataclass(frozen=True)
class PlanningProblem:
    """Drive y = (x, y, theta) from k(x0) to ``target`` at time T (Sect. 3)."""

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
    final_error: float
    y_final: np.ndarray
    log: list[Iteration]
    trajectory: SimulationResult | None
    wall_s: float
    secondary_status: Status | None = None  # why the secondary phase ended (None: no such phase)
    detail: str = ""  # what happened, in words: the iteration, the integrator's message, ...
    n_fallbacks: int = 0  # simulations that needed the fallback integrator
    max_simulation_s: float = 0.0
    warm_start: str = ""  # optimal: where the optimizer started
    optimality: float = np.nan  # optimal: the optimizer's measure at the returned plan

    @property
    def converged(self) -> bool:
        return self.status is Status.converged

    @property
    def message(self) -> str:
        return f"{self.status.value} {self.detail}".strip()


def endpoint_map(problem: PlanningProblem, lam: np.ndarray, options: IntegratorOptions = IntegratorOptions()):
    """K(lambda) = k(x(T)) and 0J(lambda) = C(T) J(T) (Eqs. 12, 43, 45); (None, None) on failure."""
    sim = simulate(problem.model, problem.basis, lam, problem.x0, options=options)
    if not sim.success:
        return None, None
    p = problem.model.pack()
    return output(sim.x_final, p), output_matrix(p) @ sim.jacobian


@dataclass
class _Run:
    """The bookkeeping of one run: simulations, history, the best iterates and the budget."""

    problem: PlanningProblem
    options: PlannerOptions
    deadline: float
    history: list[Iteration] = field(default_factory=list)
    closest: tuple | None = None  # (lambda, |0e|, y, k) with the smallest |0e|
    met: tuple | None = None  # the same for the iterate returned when the primary task is met
    n_fallbacks: int = 0
    max_simulation_s: float = 0.0
    secondary_phase: bool = False  # the run goes on after the primary task is met (stop_rule=secondary)
    warm_start: str = ""
    optimality: float = np.nan
    p: np.ndarray = field(init=False)  # the model's packed parameters
    integrator: IntegratorOptions | None = None  # the iterations' tolerances, if not the options'

    def __post_init__(self) -> None:
        self.p = self.problem.model.pack()

    def simulate(self, k: int, lam: np.ndarray, n_output: int = 0) -> SimulationResult:
        """An iteration's simulation (in the run's budget), or the returned plan's (n_output > 0)."""
        p = self.problem
        sim = simulate(
            p.model,
            p.basis,
            lam,
            p.x0,
            n_output=n_output,
            sensitivity=n_output == 0,
            options=self.options.integrator if n_output else (self.integrator or self.options.integrator),
            deadline=None if n_output else self.deadline,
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

    def ending(self, reason: Status, detail: str) -> tuple[Status, Status | None, str]:
        """(status, secondary status, detail); once the primary task is met, a failure ends its phase."""
        if self.met is not None and not self.secondary_phase:
            return Status.converged, None, detail
        if self.met is not None and reason is not Status.converged:
            return Status.converged, reason, f"The secondary phase ended: {reason.value} {detail}".strip()
        if self.met is not None:
            return Status.converged, Status.converged, detail
        return reason, None, detail

    def over_budget(self) -> bool:
        return time.perf_counter() > self.deadline


def plan(
    problem: PlanningProblem, options: PlannerOptions = PlannerOptions(), *, n_output: int = 401
) -> PlanResult:
    """Run Eq. 46/47 from ``problem.lambda0``; then simulate the returned plan on ``n_output`` samples.

    Returns the converged iterate (with ``stop_rule="secondary"``: the last one
    with |0e| < tol), or, if the run fails, the iterate with the smallest |0e|.
    """
    start = time.perf_counter()
    run = _Run(problem, options, start + options.max_wall_s)
    task = problem.task if options.decay[1] > 0 else None
    if options.method == "optimal" and problem.task is None:
        raise InvalidValue("planner.method: 'optimal' needs a secondary objective (energy or slip)")
    if problem.task is not None and task is None and options.method != "optimal":
        log.warning("secondary task %r is ignored: its decay rate gamma1 is 0", problem.task.name)
    unreachable = out_of_reach(problem.model, problem.x0, problem.target, problem.basis.horizon)
    if unreachable:
        status, secondary, detail = Status.infeasible, None, unreachable
    else:
        iterate = {"ecsa": _iterate_ecsa, "robust": _iterate_robust, "optimal": _iterate_optimal}
        status, secondary, detail = iterate[options.method](run, task)
    lam, err, y, k_best = run.met or run.closest or (problem.lambda0, np.nan, np.full(3, np.nan), 0)
    if status is not Status.converged:
        detail = f"{detail} Stored: iteration {k_best}, the smallest |0e| = {err:.3g} reached.".strip()
    traj = run.simulate(k_best, lam, n_output=n_output) if n_output else None
    if not np.isfinite(err) and traj is not None and traj.success:  # nothing iterated (infeasible)
        y = output(traj.x_final, run.p)
        err = float(np.linalg.norm(y - problem.target))
    if traj is not None and not traj.success:
        status, detail = Status.integrator_failure, f"{detail} The returned plan's trajectory: {traj.message}"
    wall = time.perf_counter() - start
    log.info(
        "%s after %d iterations, |0e| = %.3e, %.2f s. %s", status.name, len(run.history), err, wall, detail
    )
    return PlanResult(
        status, lam, len(run.history), err, y, run.history, traj, wall,
        secondary_status=secondary,
        detail=detail,
        n_fallbacks=run.n_fallbacks,
        max_simulation_s=run.max_simulation_s,
        warm_start=run.warm_start,
        optimality=run.optimality,
    )  # fmt: skip


@dataclass
class _Point:
    """An evaluated iterate: lambda, its simulation, y(T), 0e, |0e|, 1K and 1J."""

    lam: np.ndarray
    sim: SimulationResult
    y: np.ndarray
    e0: np.ndarray
    err: float
    value: float
    j1: np.ndarray | None


def _evaluate(run: _Run, k: int, lam: np.ndarray, task) -> _Point | SimulationResult:
    """The iterate at ``lam``, or the failed simulation."""
    sim = run.simulate(k, lam)
    if not sim.success:
        return sim
    y = output(sim.x_final, run.p)
    e0 = y - run.problem.target
    value, j1 = (np.nan, None) if task is None else task.value_and_jacobian(sim, run.problem.basis, lam)
    return _Point(lam, sim, y, e0, float(np.linalg.norm(e0)), float(value), j1)


def _secondary_ending(run: _Run, point: _Point, prev_value, n_secondary: int):
    """How the run ends at an iterate with |0e| < tol, or None while the secondary phase goes on."""
    options = run.options
    if not run.secondary_phase:
        return run.ending(Status.converged, "")
    if n_secondary >= options.secondary_max_iter:
        return run.ending(Status.max_iterations, f"{n_secondary} secondary iterations.")
    if prev_value is not None and prev_value - point.value < options.secondary_rtol * abs(prev_value):
        return run.ending(Status.converged, "")
    return None


def _iterate_ecsa(run: _Run, task: SecondaryTask | None) -> tuple[Status, Status | None, str]:
    """Eqs. 46/47 with the fixed decay rates; returns how the run ended."""
    problem, options = run.problem, run.options
    c = output_matrix(run.p)
    lam = problem.basis.check(problem.lambda0).copy()
    lam_scale = max(float(np.linalg.norm(lam)), 1.0)
    e_first, prev_value, n_secondary = None, None, 0
    run.secondary_phase = options.stop_rule == "secondary" and task is not None
    for k in range(options.max_iter + options.secondary_max_iter + 1):
        if run.over_budget():
            return run.ending(Status.time_limit, f"{options.max_wall_s:g} s used by iteration {k}.")
        t_iter = time.perf_counter()
        point = _evaluate(run, k, lam, task)
        if not isinstance(point, _Point):
            return run.ending(Status.integrator_failure, f"Iteration {k}: {point.message}")
        err, value = point.err, point.value
        e_first = err if e_first is None else e_first
        if not np.isfinite(err) or err > DIVERGENCE_FACTOR * max(e_first, 1.0):
            _record(run, k, err, value, np.nan, np.nan, point.sim, t_iter)
            return run.ending(Status.diverged, f"Iteration {k}: |0e| = {err:.3g} from {e_first:.3g}.")
        run.consider(lam, err, point.y, k)
        if err < options.tol:
            run.met = (lam.copy(), err, point.y, k)
            ending = _secondary_ending(run, point, prev_value, n_secondary)
            if ending is not None:
                _record(run, k, err, value, 0.0, np.nan, point.sim, t_iter)
                return ending
            n_secondary, prev_value = n_secondary + 1, value
        elif k >= options.max_iter:
            _record(run, k, err, value, np.nan, np.nan, point.sim, t_iter)
            return run.ending(Status.max_iterations, f"|0e| = {err:.3g} after {k} iterations.")
        step, cond = _step(c @ point.sim.jacobian, point.e0, point.j1, value, options.decay)
        if step is None:
            _record(run, k, err, value, np.nan, cond, point.sim, t_iter)
            return run.ending(Status.singular, f"Iteration {k}: cond(0G) = {cond:.3g}.")
        _record(run, k, err, value, float(np.linalg.norm(step)), cond, point.sim, t_iter)
        lam = lam - step
        if not np.linalg.norm(lam) <= LAMBDA_GROWTH * lam_scale:
            return run.ending(
                Status.diverged, f"Iteration {k}: |lambda| = {np.linalg.norm(lam):.3g}, from {lam_scale:.3g}."
            )
    return run.ending(Status.max_iterations, "")


def _iterate_robust(run: _Run, task: SecondaryTask | None) -> tuple[Status, Status | None, str]:
    """Levenberg-Marquardt on the endpoint map with an acceptance test (see PlannerOptions.method).

    One record per simulation: its |0e|, the step and damping that produced its
    lambda, and whether it was accepted.
    """
    problem, options = run.problem, run.options
    c = output_matrix(run.p)
    lam_scale = max(float(np.linalg.norm(problem.lambda0)), 1.0)
    run.secondary_phase = options.stop_rule == "secondary" and task is not None
    damping, prev_value, n_secondary, k = options.damping0, None, 0, 0
    t_iter = time.perf_counter()
    point = _evaluate(run, 0, problem.basis.check(problem.lambda0).copy(), task)
    if not isinstance(point, _Point):
        return run.ending(Status.integrator_failure, f"Iteration 0: {point.message}")
    _record(run, 0, point.err, point.value, 0.0, np.nan, point.sim, t_iter)
    while True:
        run.consider(point.lam, point.err, point.y, k)
        if point.err < options.tol:
            run.met = (point.lam.copy(), point.err, point.y, k)
            ending = _secondary_ending(run, point, prev_value, n_secondary)
            if ending is not None:
                return ending
            n_secondary, prev_value = n_secondary + 1, point.value
        if k >= options.max_iter + (options.secondary_max_iter if run.met else 0):
            return run.ending(Status.max_iterations, f"|0e| = {point.err:.3g} after {k} simulations.")
        j0 = c @ point.sim.jacobian
        g = j0 @ j0.T
        scale = max(float(np.trace(g)) / g.shape[0], 1e-300)
        with_task = task is not None
        while True:  # trial steps from `point` until one is accepted
            if run.over_budget():
                return run.ending(Status.time_limit, f"{options.max_wall_s:g} s used by simulation {k}.")
            if damping > options.damping_max or not np.all(np.isfinite(g)):
                return run.ending(
                    Status.infeasible,
                    f"No step reduces |0e| = {point.err:.3g} (the damping passed planner.damping_max after "
                    f"{k} simulations): the target is not reachable from here in this basis. Raise "
                    "scenario.T or basis.order, move scenario.target, or try another lambda0.",
                )
            step = _damped_step(j0, g, damping * scale, point, task if with_task else None, options.decay[1])
            k, t_iter = k + 1, time.perf_counter()
            trial_lam = point.lam - step
            grown = not np.linalg.norm(trial_lam) <= LAMBDA_GROWTH * lam_scale
            trial = None if grown else _evaluate(run, k, trial_lam, task)
            met = run.met is not None
            ok = isinstance(trial, _Point) and (
                trial.err <= point.err or (met and trial.err < 0.5 * options.tol)
            )
            if isinstance(trial, _Point):
                _record(
                    run, k, trial.err, trial.value, float(np.linalg.norm(step)), np.nan, trial.sim, t_iter
                )
                run.history[-1].accepted, run.history[-1].damping = ok, damping * scale
            if ok:
                damping, point = max(damping / options.damping_factor, 1e-12), trial
                break
            if with_task:
                with_task = False  # drop the secondary part of the trial step first
            else:
                damping *= options.damping_factor


def _iterate_optimal(run: _Run, task: SecondaryTask | None) -> tuple[Status, Status | None, str]:
    """The optimum of the secondary objective on the target (see PlannerOptions.method)."""
    problem, options = run.problem, run.options
    warm, source = _warm_start(run, task)
    if warm.met is None:
        run.closest = warm.closest
        return (
            Status.max_iterations,
            None,
            f"The warm start ({source}) did not converge; nothing to optimize.",
        )
    lam_w = warm.met[0]
    run.integrator = options.integrator.tightened(OPTIMIZER_TOL_FACTOR)
    start = _evaluate(run, len(run.history), lam_w, problem.task)
    if not isinstance(start, _Point):
        return Status.integrator_failure, None, f"The warm start's plan: {start.message}"
    run.warm_start = f"{source} (stop_rule=first), {len(warm.history)} iterations, 1K = {start.value:.6g}"
    c = output_matrix(run.p)
    points: dict[bytes, _Point] = {lam_w.tobytes(): start}

    def point(lam):
        if lam.tobytes() not in points:
            pt = _evaluate(run, len(run.history), lam.copy(), problem.task)
            if not isinstance(pt, _Point):
                raise EvaluationFailed(pt.message)
            points.clear()
            points[lam.tobytes()] = pt
        return points[lam.tobytes()]

    found = minimise_on_target(
        lambda lam: (point(lam).value, point(lam).j1),
        lambda lam: (point(lam).e0, c @ point(lam).sim.jacobian),
        lam_w,
        gtol=options.optimality_tol * max(float(np.max(np.abs(start.j1))), 1e-300),
        constraint_tol=0.1 * options.tol,
        max_iter=options.optimizer_max_iter,
        deadline=run.deadline,
        hessian=getattr(problem.task, "hessian", lambda basis: None)(problem.basis),
    )
    previous = lam_w
    for step in found.steps:
        size = float(np.linalg.norm(step.lam - previous))
        k = len(run.history)
        run.history.append(
            Iteration(k, step.violation, step.value, size, np.nan, 0, 0.0, optimality=step.optimality)
        )
        previous = step.lam
    return _verify_optimum(run, found, start)


#: The optimizer's simulations have tolerances this much tighter than the run's: near the optimum its
#: merit reductions fall below the default integration error of y(T), and trust-constr stalls on
#: xtol (with BDF it did so in 1(b) until atol shrank too; see IntegratorOptions.tightened).
OPTIMIZER_TOL_FACTOR = 1e-2


def _warm_start(run: _Run, task) -> tuple[_Run, str]:
    """This config's ECSA plan under stop_rule 'first', or robust's if ECSA does not converge."""
    for method in ("ecsa", "robust"):
        options = dataclasses.replace(run.options, method=method, stop_rule="first")
        warm = _Run(run.problem, options, run.deadline)
        (_iterate_ecsa if method == "ecsa" else _iterate_robust)(warm, task)
        run.history += warm.history
        run.n_fallbacks += warm.n_fallbacks
        run.max_simulation_s = max(run.max_simulation_s, warm.max_simulation_s)
        if warm.met is not None:
            break
    return warm, method


def _verify_optimum(run: _Run, found, start: _Point) -> tuple[Status, Status | None, str]:
    """Re-simulate the optimizer's plan; keep it if it meets the target and beats the warm start."""
    tol, k = run.options.tol, len(run.history)
    check = _evaluate(run, k, np.asarray(found.lam, dtype=float), run.problem.task)
    run.consider(start.lam, start.err, start.y, k)
    run.met = (start.lam.copy(), start.err, start.y, k)
    what = f"Warm start: {run.warm_start}. Optimizer: {found.message.strip()}"
    if not isinstance(check, _Point) or not check.err < tol or check.value > start.value:
        miss = (
            check.message
            if not isinstance(check, _Point)
            else f"|0e| = {check.err:.3g}, 1K = {check.value:.6g}"
        )
        return (
            Status.max_iterations,
            None,
            f"{what} Its plan fails on re-simulation ({miss}); stored: the warm start.",
        )
    run.met = (check.lam.copy(), check.err, check.y, k)
    run.optimality = found.optimality
    measure = f"optimality {found.optimality:.3g} vs tolerance {found.gtol:.3g}"
    if found.stopped == "time":
        return Status.time_limit, None, f"{what} Stopped at planner.max_run_s; {measure}."
    if not found.optimal:
        return Status.not_optimal, None, f"{what} Target met on re-simulation, but {measure}."
    return Status.converged, None, f"{what} Target met on re-simulation; {measure}."


def _damped_step(j0, g, mu, point: _Point, task, gamma1) -> np.ndarray:
    """0J^T (0G + mu I)^-1 0e, plus gamma1 (I - 0J^T (0G + mu I)^-1 0J) 1J# 1K with a task."""
    g_mu = g + mu * np.eye(g.shape[0])
    step = j0.T @ np.linalg.solve(g_mu, point.e0)
    if task is not None and gamma1 > 0 and point.j1 is not None:
        norm2 = float(point.j1 @ point.j1)
        if norm2 > 0:
            j1_pinv = point.j1 / norm2
            step = step + gamma1 * point.value * (j1_pinv - j0.T @ np.linalg.solve(g_mu, j0 @ j1_pinv))
    return step


def _step(j0, e0, j1, value, decay):
    """The update of Eq. 46 (j1 None) or Eq. 47; None if 0G is singular."""
    if not (np.all(np.isfinite(j0)) and (j1 is None or np.all(np.isfinite(j1)))):
        return None, np.inf
    g = j0 @ j0.T
    cond = float(np.linalg.cond(g))
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        return None, cond
    g_inv_j0 = np.linalg.solve(g, j0)  # 0G^-1 0J
    step = decay[0] * (j0.T @ np.linalg.solve(g, e0))
    if j1 is not None and decay[1] > 0:
        norm2 = float(j1 @ j1)
        if norm2 > 0:
            j1_pinv = j1 / norm2  # 1J^T 1G^-1
            projected = j1_pinv - j0.T @ (g_inv_j0 @ j1_pinv)  # 0P 1J#
            step = step + decay[1] * projected * value
    return step, cond


def _record(run, k, err, value, step_norm, cond, sim, t_iter):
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
