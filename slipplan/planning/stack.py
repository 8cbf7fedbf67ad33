"""A stack of secondary tasks in decreasing priority, the recursive task-priority step (Eqs. 22-24, 47).

With the primary task 0 (the terminal error 0e, Eq. 43) and tasks 1..z below it,

    dlambda = gamma0 0J^T 0G^-1 0e + sum_i gamma_i P_{i-1} iJ# iK,    iJ# = iJ^T / (iJ iJ^T)

where P_0 = I - 0J^T 0G^-1 0J is the primary task's null-space projector (Eq. 47) and
P_i = P_{i-1} - P_{i-1} iJ^T iJ P_{i-1} / (iJ P_{i-1} iJ^T) the projector onto the null space of
0J, 1J, ..., iJ together: each task moves lambda only where no task above it is disturbed to first
order.  A task whose row vanishes (an obstacle the path keeps clear of) adds neither a step nor a
constraint.  With one task it is Eq. 47.  The damped form (the robust method) starts from
P_0 = I - 0J^T (0G + mu I)^-1 0J with gamma0 = 1, as :func:`slipplan.planning.steps.damped_step`.
"""

from __future__ import annotations

import numpy as np

from slipplan.validation import check, require

DEPENDENT = 1e-10  # a row whose projection keeps less than this share of |iJ|^2 adds no constraint


class TaskStack:
    """Tasks in decreasing priority, each with its decay rate gamma_i (``objective.decays``).

    ``decay`` (the planner's gamma1, ``objective.decay1``, 1 by default) multiplies every rate;
    ``value_and_jacobian`` is the lowest task's (what the stop rule ``secondary`` and the
    iteration log follow), ``rows`` every task's.
    """

    name = "stack"
    decay = 1.0

    def __init__(self, tasks, decays=None) -> None:
        self.tasks = list(tasks)
        require(len(self.tasks) > 0, "objective.tasks", "a stack needs at least one task")
        names = [t.name for t in self.tasks]
        require(len(set(names)) == len(names), "objective.tasks", f"names a task twice: {names}")
        rates = [t.decay for t in self.tasks] if decays is None else list(decays)
        require(len(rates) == len(self.tasks), "objective.decays", f"needs one rate per task {names}")
        self.decays = [check("objective.decays", g) for g in rates]
        self.samples = max(getattr(t, "samples", 0) for t in self.tasks)

    def rows(self, sim, basis, lam) -> list[tuple[float, np.ndarray]]:
        """(iK, iJ) of each task, in priority order."""
        return [t.value_and_jacobian(sim, basis, lam) for t in self.tasks]

    def value_and_jacobian(self, sim, basis, lam):
        return self.tasks[-1].value_and_jacobian(sim, basis, lam)


def stack_step(j0, e0, rows, gammas, reaching, gamma0: float = 1.0, mu: float = 0.0) -> np.ndarray:
    """The recursive task-priority step above; ``rows`` [(iK, iJ)], ``gammas`` [gamma_i].

    ``reaching[i]``: task i can reach iK = 0 (a constraint task's penalty), and its step is
    gamma_i iK P iJ^T / (iJ P iJ^T), the pseudo-inverse of its projected row (iJ P_{i-1})#: to
    first order iK shrinks by gamma_i in the null space of the tasks above, however little of
    iJ that null space keeps.  Otherwise (energy, slip: a minimum above 0) it is Eq. 47's
    gamma_i iK P iJ#, which vanishes where the projected gradient does.
    """
    g = j0 @ j0.T + mu * np.eye(j0.shape[0])
    step = gamma0 * (j0.T @ np.linalg.solve(g, e0))
    projector = np.eye(j0.shape[1]) - j0.T @ np.linalg.solve(g, j0)
    for (value, row), gamma, reach in zip(rows, gammas, reaching, strict=True):
        norm2 = float(row @ row)
        if not norm2 > 0:
            continue
        projected = projector @ row
        kept = float(row @ projected)
        if gamma > 0 and (kept > DEPENDENT * norm2 or not reach):
            step = step + gamma * value * projected / (kept if reach else norm2)
        if kept > DEPENDENT * norm2:
            projector = projector - np.outer(projected, projected) / kept
    return step


def rates(task, gamma1: float) -> tuple[list[float], list[bool]]:
    """gamma_i of each task of ``task`` (a stack, or one constraint task) and whether it can reach 0."""
    members = getattr(task, "tasks", [task])
    decays = getattr(task, "decays", [1.0])
    return [gamma1 * g for g in decays], [hasattr(t, "check") for t in members]
