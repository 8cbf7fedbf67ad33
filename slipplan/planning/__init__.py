"""Planning: the problem, the methods (ECSA, robust, optimal), secondary tasks and reachability.

``plan(problem, options)`` runs ``options.method`` (:data:`slipplan.planning.methods.METHODS`).
The names below load on first use, so that importing the problem's types compiles nothing.
"""

from __future__ import annotations

import importlib

_PUBLIC = {
    "plan": "slipplan.planning.planner",
    "validate": "slipplan.planning.problem",
    "PlannerOptions": "slipplan.planning.problem",
    "PlanningProblem": "slipplan.planning.problem",
    "PlanResult": "slipplan.planning.problem",
    "Status": "slipplan.planning.problem",
}
__all__ = sorted(_PUBLIC)


def __getattr__(name: str):
    if name not in _PUBLIC:
        raise AttributeError(f"module 'slipplan.planning' has no attribute {name!r}")
    return getattr(importlib.import_module(_PUBLIC[name]), name)
