"""The constraint tasks as inequality constraints of the optimum (``planner.method=optimal``).

The optimal method minimises the problem's minimising task (energy or slip: a stack's last such
task; the energy, Eq. 36, where the objective has none, e.g. ``objective=obstacles``) on the target,
and each constraint task becomes inequalities g(lambda) >= 0 at fixed nodes on [0, T]:

- obstacles: d_k(t_j) - margin - AIM_OFFSET at the :data:`~slipplan.planning.obstacles.SAMPLES`
  nodes the simulation interpolates, with the exact rows n_k^T J_xy(t_j) (Eq. 45);
- torque_limit: L (1 - AIM_SHARE) -+ u_i(t_j) at :data:`TORQUE_NODES` nodes, linear in lambda.

The offsets leave room between the nodes: the plan is then checked at every integrator step of
its re-simulation (:mod:`slipplan.planning.constraint`).  With inequalities the optimizer is
scipy's SLSQP (trust-constr's interior point crept along its barrier, an iteration a second, on
Fig. 3's problem), and its first-order measure is computed here (:func:`first_order`).
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import lsq_linear, minimize

from slipplan.planning.methods.optimizer import EvaluationFailed, OptimizerResult, OptimizerStep
from slipplan.planning.objectives import EnergyTask, constraint_tasks
from slipplan.planning.obstacles import AIM_OFFSET
from slipplan.planning.torque import AIM_SHARE

TORQUE_NODES = 401  # 10 ms apart at T = 4 s
FTOL = 1e-12  # SLSQP's own stop on the objective's change; the first-order test decides before it
ACTIVE = 1e-6  # an inequality g <= this (m, N m) is active for the multipliers' estimate
FEASIBLE = 1e-9  # every g >= -this: the nodes' inequalities hold


def minimised(task, energy_weight):
    """The task the optimum minimises: ``task`` itself, a stack's last minimising task, or the energy."""
    members = getattr(task, "tasks", [task])
    own = [t for t in members if not hasattr(t, "check")]
    return own[-1] if own else EnergyTask(energy_weight)


def inequalities(task, point, basis) -> list:
    """(g, dg/dlambda) maps, g >= 0, of each constraint task of ``task``; ``point(lam)`` the iterate."""
    found = []
    for member in constraint_tasks(task):
        if member.name == "obstacles" and len(member.obstacles):
            found.append(_clearance(member, point))
        elif member.name == "torque_limit":
            rows = basis.rows(np.linspace(0.0, basis.horizon, TORQUE_NODES))
            a = np.kron(np.eye(basis.n_inputs), rows)  # u_i(t_j) = a lambda, wheel-major
            bound, both = member.limit * (1.0 - AIM_SHARE), np.vstack([-a, a])
            found.append(lambda lam, both=both, bound=bound: (bound - both @ lam, -both))
    return found


def _clearance(task, point):
    discs, floor = task.obstacles, task.margin + AIM_OFFSET

    def values_and_rows(lam):
        sim = point(lam).sim
        offset = sim.x[:, None, :2] - discs[None, :, :2]
        dist = np.maximum(np.linalg.norm(offset, axis=2), 1e-12)
        rows = np.einsum("nki,nis->nks", offset / dist[:, :, None], sim.sensitivities[:, :2, :])
        return (dist - discs[None, :, 2] - floor).reshape(-1), rows.reshape(-1, rows.shape[-1])

    return values_and_rows


def minimise_with_inequalities(objective, constraint, lam0, *, rel_tol, constraint_tol, max_iter, deadline,
                               hessian=None, inequalities=()) -> OptimizerResult:  # fmt: skip
    """SLSQP: min ``objective`` with ``constraint(lam)[0] = 0`` and every g >= 0 of ``inequalities``.

    The same maps and result as :func:`~slipplan.planning.methods.optimal.minimise_on_target`.
    SLSQP works in x = S lambda, S = sqrt(diag(hessian)) where the objective has its exact Hessian
    (the energy's Q, diagonal): its first quasi-Newton model, the identity, is then exact (in lambda
    a first step of about Q lambda went far enough to leave the integrator minutes in its Radau
    fallback).  It stops at the first iterate that passes :func:`first_order`'s test with the
    constraint within ``constraint_tol``.
    """
    lam0 = np.asarray(lam0, dtype=float)
    scale = np.sqrt(np.diag(hessian(lam0))) if hessian is not None else np.ones_like(lam0)
    steps: list[OptimizerStep] = []
    state = {"optimal": False, "gtol": np.inf}

    def scaled(fn):  # a map (value, d/dlambda) of lambda as (value, d/dx) of x
        return lambda x: (fn(x / scale)[0], fn(x / scale)[1] / scale)

    maps = [("eq", scaled(constraint))] + [("ineq", scaled(g)) for g in inequalities]
    cons = [{"type": kind, "fun": lambda x, m=m: m(x)[0], "jac": lambda x, m=m: m(x)[1]} for kind, m in maps]
    f = scaled(objective)

    def stop_test(x):
        lam = x / scale
        measure, state["gtol"], feasible = first_order(objective, constraint, inequalities, lam, rel_tol)
        residual = constraint(lam)[0]
        state["optimal"] = (
            measure <= state["gtol"] and feasible and float(np.max(np.abs(residual))) < constraint_tol
        )
        steps.append(OptimizerStep(lam, objective(lam)[0], float(np.linalg.norm(residual)), measure))
        if state["optimal"] or time.perf_counter() > deadline:
            raise StopIteration

    try:
        options = {"maxiter": max_iter, "ftol": FTOL}
        res = minimize(lambda x: f(x)[0], lam0 * scale, jac=lambda x: f(x)[1], method="SLSQP",
                       constraints=cons, callback=stop_test, options=options)  # fmt: skip
    except EvaluationFailed as err:
        last = steps[-1] if steps else OptimizerStep(lam0, np.nan, np.nan, np.inf)
        return OptimizerResult(last.lam, last.value, np.inf, np.inf, len(steps), str(err), str(err), steps)
    last = steps[-1] if steps else OptimizerStep(lam0, np.nan, np.nan, np.inf)
    stopped = "time" if time.perf_counter() > deadline and not state["optimal"] else ""
    return OptimizerResult(last.lam, last.value, last.optimality, state["gtol"], len(steps),
                           f"SLSQP: {res.message}", stopped, steps, state["optimal"])  # fmt: skip


def first_order(objective, constraint, inequalities, lam, rel_tol: float):
    """(|grad f - A_e^T mu - G_a^T nu|_inf, rel_tol |grad f|_inf, every g >= -FEASIBLE).

    The multipliers are the least-squares ones with nu >= 0 on the active inequalities (g <= ACTIVE),
    computed here from the maps alone."""
    _, grad = objective(lam)
    rows, values = [constraint(lam)[1]], []
    for g in inequalities:
        value, jac = g(lam)
        rows.append(jac[value <= ACTIVE])
        values.append(value)
    a = np.vstack(rows)
    n_eq = rows[0].shape[0]
    lower = np.r_[np.full(n_eq, -np.inf), np.zeros(a.shape[0] - n_eq)]
    fit = lsq_linear(a.T, grad, bounds=(lower, np.full(a.shape[0], np.inf)))
    measure = float(np.max(np.abs(grad - a.T @ fit.x)))
    feasible = all(float(np.min(v)) >= -FEASIBLE for v in values)
    return measure, rel_tol * max(float(np.max(np.abs(grad))), 1e-300), feasible
