"""The optimum in the same basis: min 1K(lambda) subject to k(x(T)) = y_d (issue 9).

``minimise_on_target`` is scipy's ``trust-constr`` (equality-constrained SQP
with BFGS Hessians) fed the exact derivatives the simulation already has: the
objective's gradient (Q lambda for the energy, int dH/dx J dt for the slip,
Eq. 44) and the constraint Jacobian 0J = C J(T) (Eqs. 43, 45).  It knows
nothing of the planner: the caller passes the two maps and reads back the
optimizer's own first-order optimality measure (the infinity norm of the
Lagrangian's gradient) beside the tolerance it was given.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import BFGS, NonlinearConstraint, minimize

RESTARTS = 3  # fresh starts of trust-constr after it stalls on its trust radius


class EvaluationFailed(Exception):
    """Raised by the caller's maps when a simulation fails; ends the optimization."""


@dataclass
class OptimizerStep:
    lam: np.ndarray
    value: float
    violation: float  # |k(x(T)) - y_d|
    optimality: float  # the Lagrangian's gradient, infinity norm


@dataclass
class OptimizerResult:
    lam: np.ndarray
    value: float
    optimality: float
    gtol: float
    iterations: int
    message: str
    stopped: str  # "" or why it stopped early: "time", or the failed evaluation's message
    steps: list[OptimizerStep] = field(default_factory=list)

    @property
    def optimal(self) -> bool:
        return not self.stopped and self.optimality <= self.gtol


def minimise_on_target(
    objective: Callable[[np.ndarray], tuple[float, np.ndarray]],
    constraint: Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]],
    lam0: np.ndarray,
    *,
    gtol: float,
    constraint_tol: float,
    max_iter: int,
    deadline: float,
    hessian: Callable[[np.ndarray], np.ndarray] | None = None,
) -> OptimizerResult:
    """Minimise ``objective`` from ``lam0`` subject to ``constraint(lam)[0] = 0``.

    ``objective(lam)`` returns (value, gradient), ``constraint(lam)`` returns
    (residual, Jacobian); both may raise :class:`EvaluationFailed`.  ``hessian``, if
    given, is the objective's exact Hessian (else a BFGS model).  trust-constr
    stops when both its optimality measure and its constraint violation are
    below ``gtol``; the residual is scaled by gtol / constraint_tol so that the
    second test means max |residual| < constraint_tol (the optimality measure
    does not depend on the scaling: the multipliers absorb it).
    """
    scale = gtol / constraint_tol
    steps: list[OptimizerStep] = []
    stop = {"why": ""}

    def callback(lam, state) -> bool:
        residual, _ = constraint(lam)
        steps.append(
            OptimizerStep(lam.copy(), float(state.fun), float(np.linalg.norm(residual)), state.optimality)
        )
        if time.perf_counter() > deadline:
            stop["why"] = "time"
            return True
        return False

    con = NonlinearConstraint(
        lambda lam: scale * constraint(lam)[0],
        0.0,
        0.0,
        jac=lambda lam: scale * constraint(lam)[1],
        hess=BFGS(),
    )
    lam, nit, res = np.asarray(lam0, dtype=float), 0, None
    try:
        for _ in range(RESTARTS + 1):  # a stall on the trust radius (xtol) restarts the BFGS model
            with warnings.catch_warnings():
                warnings.simplefilter("ignore")  # "delta_grad == 0.0" from BFGS near the optimum
                res = minimize(
                    lambda lam: objective(lam)[0],
                    lam,
                    jac=lambda lam: objective(lam)[1],
                    hess=hessian or BFGS(),
                    method="trust-constr",
                    constraints=[con],
                    callback=callback,
                    options={"gtol": gtol, "xtol": 1e-12, "maxiter": max(max_iter - nit, 1)},
                )
            lam, nit = res.x, nit + int(res.nit)
            if res.status != 2 or stop["why"] or nit >= max_iter:  # 2: xtol
                break
    except EvaluationFailed as err:
        last = steps[-1] if steps else OptimizerStep(lam0, np.nan, np.nan, np.inf)
        return OptimizerResult(
            last.lam, last.value, last.optimality, gtol, len(steps), str(err), str(err), steps
        )
    return OptimizerResult(
        lam, float(res.fun), float(res.optimality), gtol, nit, res.message, stop["why"], steps
    )
