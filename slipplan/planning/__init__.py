"""Planning: the problem, the methods (ECSA, robust, optimal), secondary tasks and reachability.

``plan(problem, options)`` runs ``options.method`` (:data:`slipplan.planning.methods.METHODS`).
The names below load on first use, so that importing the problem's types compiles nothing.
"""

from __future__ import annotations

from slipplan.registry import lazy_attributes

_PUBLIC = {
    "plan": "slipplan.planning.planner",
    "validate": "slipplan.planning.problem",
    "PlannerOptions": "slipplan.planning.problem",
    "PlanningProblem": "slipplan.planning.problem",
    "PlanResult": "slipplan.planning.problem",
    "Status": "slipplan.planning.problem",
}
__all__ = sorted(_PUBLIC)


__getattr__ = lazy_attributes(__name__, _PUBLIC)
