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
Fig. 3's problem), and its first-order measure is computed here from SLSQP's multipliers.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.optimize import minimize

from slipplan.planning.methods.optimizer import EvaluationFailed, OptimizerResult, OptimizerStep
from slipplan.planning.objectives import EnergyTask, constraint_tasks
from slipplan.planning.obstacles import AIM_OFFSET
from slipplan.planning.torque import AIM_SHARE

TORQUE_NODES = 401  # 10 ms apart at T = 4 s
FTOL = 1e-9  # SLSQP's stop on the objective's change; the first-order test below decides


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

    The same maps and result as :func:`~slipplan.planning.methods.optimal.minimise_on_target`
    (``hessian`` is not used); optimal means the Lagrangian's gradient (inf-norm) at the result is
    at most ``rel_tol`` times the objective's, with max |residual| < constraint_tol and every g >= 0.
    """
    steps: list[OptimizerStep] = []
    cons = [{"type": "eq", "fun": lambda lam: constraint(lam)[0], "jac": lambda lam: constraint(lam)[1]}]
    cons += [
        {"type": "ineq", "fun": lambda lam, g=g: g(lam)[0], "jac": lambda lam, g=g: g(lam)[1]}
        for g in inequalities
    ]

    def record(lam):
        steps.append(
            OptimizerStep(lam.copy(), objective(lam)[0], float(np.linalg.norm(constraint(lam)[0])), np.nan)
        )
        if time.perf_counter() > deadline:
            raise StopIteration

    try:
        res = minimize(lambda lam: objective(lam)[0], np.asarray(lam0, dtype=float), method="SLSQP",
                       jac=lambda lam: objective(lam)[1], constraints=cons, callback=record,
                       options={"maxiter": max_iter, "ftol": FTOL})  # fmt: skip
    except EvaluationFailed as err:
        last = steps[-1] if steps else OptimizerStep(lam0, np.nan, np.nan, np.inf)
        return OptimizerResult(last.lam, last.value, np.inf, np.inf, len(steps), str(err), str(err), steps)
    lam = res.x
    measure, gtol, feasible = _first_order(objective, constraint, inequalities, lam, res.multipliers, rel_tol)
    optimal = measure <= gtol and feasible and float(np.max(np.abs(constraint(lam)[0]))) < constraint_tol
    stopped = "time" if time.perf_counter() > deadline and not optimal else ""
    return OptimizerResult(lam, float(res.fun), measure, gtol, int(res.nit), f"SLSQP: {res.message}", stopped,
                           steps, optimal)  # fmt: skip


def _first_order(objective, constraint, inequalities, lam, multipliers, rel_tol: float):
    """(|grad f - A^T mu|_inf, rel_tol |grad f|_inf, every g >= -1e-9) with SLSQP's multipliers mu."""
    _, grad = objective(lam)
    rows, values = [constraint(lam)[1]], []
    for g in inequalities:
        value, jac = g(lam)
        rows.append(jac)
        values.append(value)
    a = np.vstack(rows)
    measure = float(np.max(np.abs(grad - a.T @ np.asarray(multipliers)[: a.shape[0]])))
    feasible = all(float(np.min(v)) >= -1e-9 for v in values)
    return measure, rel_tol * max(float(np.max(np.abs(grad))), 1e-300), feasible
