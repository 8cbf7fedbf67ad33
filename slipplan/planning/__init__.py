"""Planning: the problem, the methods (ECSA, robust, optimal), secondary tasks and reachability.

``plan(problem, options)`` runs ``options.method`` (:data:`slipplan.planning.methods.METHODS`).
"""

from slipplan.planning.plan import plan, validate
from slipplan.planning.problem import PlannerOptions, PlanningProblem, PlanResult, Status

__all__ = ["PlanResult", "PlannerOptions", "PlanningProblem", "Status", "plan", "validate"]
