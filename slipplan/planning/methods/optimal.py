"""The optimum in the same basis: min 1K(lambda) subject to k(x(T)) = y_d (``planner.method=optimal``).

The optimizer is scipy's ``trust-constr`` (equality-constrained SQP with BFGS Hessians, or the
objective's exact Hessian where it has one) fed the exact derivatives the simulation already
has: the objective's gradient (Q lambda for the energy, int dH/dx J dt for the slip, Eq. 44)
and the constraint Jacobian 0J = C J(T) (Eqs. 43, 45).  It starts from this config's ECSA plan
under stop_rule "first" (robust's if ECSA does not converge), and the run converges when a
re-simulation of its plan meets ``tol`` and the optimizer's first-order optimality measure (the
infinity norm of the Lagrangian's gradient) is at most ``optimality_tol`` times the objective's
gradient (inf-norm) at the same point: a scale-free test, within ``optimizer_max_iter`` iterations.
"""

from __future__ import annotations

import dataclasses
import time
import warnings
from collections.abc import Callable

import numpy as np
from scipy.optimize import BFGS, NonlinearConstraint, minimize

from slipplan.model.dynamics import output_matrix
from slipplan.planning.inequalities import inequalities, minimise_with_inequalities, minimised
from slipplan.planning.methods import ecsa, robust
from slipplan.planning.methods.optimizer import EvaluationFailed, OptimizerResult, OptimizerStep
from slipplan.planning.objectives import SecondaryTask, constraint_tasks
from slipplan.planning.problem import Iteration, Status
from slipplan.planning.run import Ending, Point, Run, evaluate

NEEDS_TASK = True  # minimises the problem's secondary objective, whatever gamma1
ADVICE: dict = {}  # its messages say what to raise
WARM_STARTS = {"ecsa": ecsa, "robust": robust}  # tried in turn, under stop_rule "first"
RESTARTS = 3  # fresh starts of trust-constr after it stalls on its trust radius
#: The optimizer's simulations have tolerances this much tighter than the run's: near the optimum its
#: merit reductions fall below the default integration error of y(T), and trust-constr stalls on
#: xtol (with BDF it did so in 1(b) until atol shrank too; see IntegratorOptions.tightened).
OPTIMIZER_TOL_FACTOR = 1e-2


def iterate(run: Run, task: SecondaryTask | None) -> Ending:
    """The optimum of the problem's secondary objective on the target, from the warm start."""
    problem, options = run.problem, run.options
    warm, source, ending = _warm_start(run, task)
    if warm.met is None:
        run.closest = warm.closest
        if ending[0] is Status.time_limit:
            return Status.time_limit, None, f"The warm start ({source}) used the time budget: {ending[2]}"
        return (
            Status.max_iterations,
            None,
            f"The warm start ({source}) did not converge; nothing to optimize.",
        )
    lam_w, own = warm.met[0], minimised(problem.task, problem.model.energy_weight)
    run.iteration_options = options.simulation.tightened(OPTIMIZER_TOL_FACTOR)
    start = evaluate(run, len(run.history), lam_w, own)
    if not isinstance(start, Point):
        return Status.integrator_failure, None, f"The warm start's plan: {start.message}"
    run.warm_start = f"{source} (stop_rule=first), {len(warm.history)} iterations, 1K = {start.value:.6g}"
    point = _cached_points(run, start, own)
    c = output_matrix(run.p)
    bounds = inequalities(problem.task, point, problem.basis)  # the constraint tasks' (none: [])
    found = (minimise_with_inequalities if bounds else minimise_on_target)(
        lambda lam: (point(lam).value, point(lam).j1),
        lambda lam: (point(lam).e0, c @ point(lam).sim.jacobian),
        lam_w,
        rel_tol=options.optimality_tol,
        constraint_tol=0.1 * options.tol,
        max_iter=options.optimizer_max_iter,
        deadline=run.deadline,
        hessian=getattr(own, "hessian", lambda basis: None)(problem.basis),
        **({"inequalities": bounds} if bounds else {}),
    )
    previous = lam_w
    for step in found.steps:
        size = float(np.linalg.norm(step.lam - previous))
        k = len(run.history)
        run.history.append(
            Iteration(k, step.violation, step.value, size, np.nan, 0, 0.0, optimality=step.optimality)
        )
        previous = step.lam
    return _verify_optimum(run, found, start, own)


def _warm_start(run: Run, task) -> tuple[Run, str, Ending]:
    """This config's plan by each of WARM_STARTS under stop_rule 'first', until one converges or time ends;
    then, if the problem has constraint tasks, Eq. 46's plan without them (the optimizer enforces them)."""
    tries = [(run.problem, task, "")]
    if constraint_tasks(run.problem.task):
        tries.append((dataclasses.replace(run.problem, task=None), None, " without the constraint tasks"))
    for problem, with_task, note in tries:
        for name, method in WARM_STARTS.items():
            options = dataclasses.replace(run.options, method=name, stop_rule="first")
            warm = Run(problem, options, run.deadline)
            ending = method.iterate(warm, with_task)
            run.absorb(warm)
            if warm.met is not None or ending[0] is Status.time_limit:
                return warm, name + note, ending
    return warm, name + note, ending


def _cached_points(run: Run, start: Point, own) -> Callable[[np.ndarray], Point]:
    """lambda -> its evaluated iterate, simulating each new lambda once (the maps ask in pairs)."""
    points: dict[bytes, Point] = {start.lam.tobytes(): start}

    def point(lam):
        if lam.tobytes() not in points:
            pt = evaluate(run, len(run.history), lam.copy(), own)
            if not isinstance(pt, Point):
                raise EvaluationFailed(pt.message)
            points.clear()
            points[lam.tobytes()] = pt
        return points[lam.tobytes()]

    return point


def _verify_optimum(run: Run, found: OptimizerResult, start: Point, own) -> Ending:
    """Re-simulate the optimizer's plan; keep it if it meets the target and beats the warm start."""
    tol, k = run.options.tol, len(run.history)
    check = evaluate(run, k, np.asarray(found.lam, dtype=float), own)
    run.consider(start.lam, start.err, start.y, k)
    run.met = (start.lam.copy(), start.err, start.y, k)
    what = f"Warm start: {run.warm_start}. Optimizer: {found.message.strip()}"
    if not isinstance(check, Point) or not check.err < tol or (check.value > start.value and start.feasible):
        miss = (
            check.message
            if not isinstance(check, Point)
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


def minimise_on_target(
    objective: Callable[[np.ndarray], tuple[float, np.ndarray]],
    constraint: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    lam0: np.ndarray,
    *,
    rel_tol: float,
    constraint_tol: float,
    max_iter: int,
    deadline: float,
    hessian: Callable[[np.ndarray], np.ndarray] | None = None,
) -> OptimizerResult:
    """Minimise ``objective`` from ``lam0`` subject to ``constraint(lam)[0] = 0``.

    ``objective(lam)`` returns (value, gradient), ``constraint(lam)`` returns (residual,
    Jacobian); both may raise :class:`EvaluationFailed`.  ``hessian``, if given, is the
    objective's exact Hessian (else a BFGS model).  It stops at the first iterate whose
    optimality measure (the Lagrangian's gradient, inf-norm, which the constraint's scaling does
    not change: the multipliers absorb it) is at most ``rel_tol`` times the objective's gradient
    there, with max |residual| < constraint_tol; trust-constr's own gtol test is off.
    """
    steps: list[OptimizerStep] = []
    stop = {"why": "", "optimal": False, "gtol": np.inf}
    callback = _stop_test(constraint, steps, stop, rel_tol, constraint_tol, deadline)
    con = _scaled_constraint(objective, constraint, lam0, rel_tol, constraint_tol)
    try:
        lam, nit, res = _restarted(
            objective, con, np.asarray(lam0, dtype=float), hessian, callback, max_iter, stop
        )
    except EvaluationFailed as err:
        last = steps[-1] if steps else OptimizerStep(lam0, np.nan, np.nan, np.inf)
        return OptimizerResult(
            last.lam, last.value, last.optimality, stop["gtol"], len(steps), str(err), str(err), steps
        )
    return OptimizerResult(
        lam,
        float(res.fun),
        float(res.optimality),
        stop["gtol"],
        nit,
        res.message,
        stop["why"],
        steps,
        stop["optimal"],
    )


def _stop_test(constraint, steps: list, stop: dict, rel_tol: float, constraint_tol: float, deadline: float):
    """trust-constr's callback: record each iterate in ``steps``; stop at the optimality test or the deadline.

    ``stop`` is updated in place: the optimality tolerance at the iterate (``gtol``), whether it
    passed the test with the constraint met (``optimal``), and why it stopped early (``why``).
    """

    def callback(lam, state) -> bool:
        residual, _ = constraint(lam)
        steps.append(
            OptimizerStep(lam.copy(), float(state.fun), float(np.linalg.norm(residual)), state.optimality)
        )
        stop["gtol"] = rel_tol * max(float(np.max(np.abs(state.grad))), 1e-300)
        stop["optimal"] = (
            state.optimality <= stop["gtol"] and float(np.max(np.abs(residual))) < constraint_tol
        )
        if not stop["optimal"] and time.perf_counter() > deadline:
            stop["why"] = "time"
        return stop["optimal"] or bool(stop["why"])

    return callback


def _scaled_constraint(objective, constraint, lam0, rel_tol: float, constraint_tol: float):
    """constraint(lam)[0] = 0 with the residual's weight in the merit function: the optimality
    tolerance at lam0 per constraint_tol."""
    scale = rel_tol * max(float(np.max(np.abs(objective(lam0)[1]))), 1e-300) / constraint_tol
    return NonlinearConstraint(
        lambda lam: scale * constraint(lam)[0],
        0.0,
        0.0,
        jac=lambda lam: scale * constraint(lam)[1],
        hess=BFGS(),
    )


def _restarted(objective, con, lam, hessian, callback, max_iter: int, stop: dict):
    """trust-constr from ``lam``, restarted (a fresh BFGS model) after a stall on its trust radius
    (xtol), at most RESTARTS times; (lam, iterations, the last result)."""
    nit, res = 0, None
    for _ in range(RESTARTS + 1):
        res = _trust_constr(objective, con, lam, hessian, callback, max(max_iter - nit, 1))
        lam, nit = res.x, nit + int(res.nit)
        stalled = res.status in (2, 4)  # the trust radius fell below xtol (4: with the constraint unmet)
        if not stalled or stop["why"] or stop["optimal"] or nit >= max_iter:
            break
    return lam, nit, res


def _trust_constr(objective, constraint, lam, hessian, callback, max_iter: int):
    with warnings.catch_warnings():
        # BFGS skips its update where two iterates' gradients agree (near the optimum) and says so
        warnings.filterwarnings("ignore", message="delta_grad == 0.0", category=UserWarning)
        return minimize(
            lambda lam: objective(lam)[0],
            lam,
            jac=lambda lam: objective(lam)[1],
            hess=hessian or BFGS(),
            method="trust-constr",
            constraints=[constraint],
            callback=callback,
            options={"gtol": 0.0, "xtol": 1e-12, "maxiter": max_iter},  # gtol: the callback's test instead
        )
