"""The ECSA Jacobian motion planner with task priority (Sect. 3, Eqs. 43-47).

    lambda_{k+1} = lambda_k - g0 0J^T 0G^-1 0e - g1 0P 1J^T 1G^-1 1e      (Eq. 47)

with 0J = C(T) J(T) (Eq. 43, 45), 0G = 0J 0J^T, 0P = I - 0J# 0J, 1G = 1J 1J^T and
1e = 1K.  Without a secondary task it is Eq. 46.  The loop never raises on a
numerical failure: the result's status says what happened.
"""

from __future__ import annotations

import enum
import logging
import time
from dataclasses import dataclass

import numpy as np

from slipplan.basis import FourierBasis
from slipplan.dynamics import output, output_matrix
from slipplan.model import SlipModel
from slipplan.objectives import SecondaryTask
from slipplan.simulate import IntegratorOptions, SimulationResult, simulate

log = logging.getLogger("slipplan.planner")

STOP_RULES = ("first", "secondary")
DIVERGENCE_FACTOR = 1e3  # an error this many times the initial one counts as divergence
SINGULAR_COND = 1e12  # condition number of the mobility matrix 0G treated as singular


class Status(enum.Enum):
    """Outcome of a planning run; each value is its message."""

    converged = "Converged: |y(T) - y_d| < tol."
    max_iterations = (
        "Reached max_iter before |y(T) - y_d| < tol; raise planner.max_iter or lower planner.decay."
    )
    singular = "The mobility matrix 0G = 0J 0J^T is singular; try another lambda0 or a larger basis.order."
    integrator_failure = "The integrator failed; tighten planner.rtol/atol or check the start state."
    diverged = "The error grew without bound; lower planner.decay (gamma0)."


@dataclass(frozen=True)
class PlannerOptions:
    """How the iteration runs and stops.

    stop_rule : "first" stops at the first |0e| < tol (the paper's rule);
        "secondary" keeps iterating Eq. 47 while |0e| < tol until the secondary
        value's relative decrease per iteration is below ``secondary_rtol``
        (or ``secondary_max_iter`` extra iterations).
    """

    decay: tuple[float, float] = (0.5, 0.0)
    tol: float = 1e-4
    max_iter: int = 200
    stop_rule: str = "first"
    secondary_rtol: float = 1e-3
    secondary_max_iter: int = 500
    integrator: IntegratorOptions = IntegratorOptions()

    def __post_init__(self) -> None:
        if self.stop_rule not in STOP_RULES:
            raise ValueError(f"stop_rule must be one of {STOP_RULES}, got {self.stop_rule!r}")
        if not (self.decay[0] > 0 and self.decay[1] >= 0):
            raise ValueError("decay rates need gamma0 > 0 and gamma1 >= 0")
        if not self.tol > 0 or self.max_iter < 1:
            raise ValueError("need tol > 0 and max_iter >= 1")


@dataclass(frozen=True)
class PlanningProblem:
    """Drive y = (x, y, theta) from k(x0) to ``target`` at time T (Sect. 3)."""

    model: SlipModel
    x0: np.ndarray
    target: np.ndarray
    basis: FourierBasis
    lambda0: np.ndarray
    task: SecondaryTask | None = None


@dataclass
class Iteration:
    k: int
    error_norm: float
    secondary_value: float
    step_norm: float
    cond_G: float
    n_steps: int
    wall_s: float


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

    @property
    def converged(self) -> bool:
        return self.status is Status.converged

    @property
    def message(self) -> str:
        return self.status.value


def endpoint_map(problem: PlanningProblem, lam: np.ndarray, options: IntegratorOptions = IntegratorOptions()):
    """K(lambda) = k(x(T)) and 0J(lambda) = C(T) J(T) (Eqs. 12, 43, 45); (None, None) on failure."""
    sim = simulate(problem.model, problem.basis, lam, problem.x0, options=options)
    if not sim.success:
        return None, None
    p = problem.model.pack()
    return output(sim.x_final, p), output_matrix(p) @ sim.jacobian


def plan(
    problem: PlanningProblem, options: PlannerOptions = PlannerOptions(), *, n_output: int = 401
) -> PlanResult:
    """Run Eq. 46/47 from ``problem.lambda0``; then simulate the final plan on ``n_output`` samples.

    With ``stop_rule="secondary"`` the run goes on after the first |0e| < tol and
    returns the last iterate that satisfied |0e| < tol.
    """
    start = time.perf_counter()
    basis, model = problem.basis, problem.model
    p = model.pack()
    c = output_matrix(p)
    lam = basis.check(problem.lambda0).copy()
    target = np.asarray(problem.target, dtype=float)
    task = problem.task if options.decay[1] > 0 else None
    if problem.task is not None and task is None:
        log.warning("secondary task %r is ignored: its decay rate gamma1 is 0", problem.task.name)
    history: list[Iteration] = []
    best = None  # (lambda, |0e|, y) of the last iterate with |0e| < tol
    err, y = np.inf, np.full(3, np.nan)
    e0_first, prev_value, n_secondary = None, None, 0
    status = Status.max_iterations
    for k in range(options.max_iter + options.secondary_max_iter + 1):
        t_iter = time.perf_counter()
        sim = simulate(model, basis, lam, problem.x0, options=options.integrator)
        if not sim.success:
            log.warning("iteration %d: integrator failed: %s", k, sim.message)
            status = Status.converged if best else Status.integrator_failure
            break
        y = output(sim.x_final, p)
        e0 = y - target
        err = float(np.linalg.norm(e0))
        e0_first = err if e0_first is None else e0_first
        value, j1 = (np.nan, None) if task is None else task.value_and_jacobian(sim, basis, lam)
        if not np.isfinite(err) or err > DIVERGENCE_FACTOR * max(e0_first, 1.0):
            _record(history, k, err, value, np.nan, np.nan, sim, t_iter)
            status = Status.converged if best else Status.diverged
            break
        if err < options.tol:
            best = (lam.copy(), err, y)
            done = options.stop_rule == "first" or task is None
            if done or _secondary_done(value, prev_value, n_secondary, options):
                _record(history, k, err, value, 0.0, np.nan, sim, t_iter)
                status = Status.converged
                break
            n_secondary += 1
            prev_value = value
        elif k >= options.max_iter:
            _record(history, k, err, value, np.nan, np.nan, sim, t_iter)
            status = Status.converged if best else Status.max_iterations
            break
        step, cond = _step(c @ sim.jacobian, e0, j1, value, options.decay)
        if step is None:
            _record(history, k, err, value, np.nan, cond, sim, t_iter)
            status = Status.converged if best else Status.singular
            break
        _record(history, k, err, value, float(np.linalg.norm(step)), cond, sim, t_iter)
        lam = lam - step
    else:
        status = Status.converged if best else Status.max_iterations
    if status is Status.converged:
        lam, err, y = best
    traj = simulate(
        model, basis, lam, problem.x0, n_output=n_output, sensitivity=False, options=options.integrator
    )
    wall = time.perf_counter() - start
    log.info("%s after %d iterations, |0e| = %.3e, %.2f s", status.name, len(history), err, wall)
    return PlanResult(status, lam, len(history), err, y, history, traj, wall)


def _secondary_done(value, prev_value, n_secondary, options) -> bool:
    if n_secondary >= options.secondary_max_iter:
        return True
    if prev_value is None:
        return False
    return (prev_value - value) < options.secondary_rtol * abs(prev_value)


def _step(j0, e0, j1, value, decay):
    """The update of Eq. 46 (j1 None) or Eq. 47; None if 0G is singular."""
    g = j0 @ j0.T
    cond = float(np.linalg.cond(g))
    if not np.isfinite(cond) or cond > SINGULAR_COND:
        return None, cond
    g_inv_j0 = np.linalg.solve(g, j0)  # 0G^-1 0J
    step = decay[0] * (j0.T @ np.linalg.solve(g, e0))
    if j1 is not None:
        j1_pinv = j1 / float(j1 @ j1)  # 1J^T 1G^-1
        projected = j1_pinv - j0.T @ (g_inv_j0 @ j1_pinv)  # 0P 1J#
        step = step + decay[1] * projected * value
    return step, cond


def _record(history, k, err, value, step_norm, cond, sim, t_iter):
    it = Iteration(k, err, float(value), step_norm, cond, sim.n_steps, time.perf_counter() - t_iter)
    history.append(it)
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
