"""The planning methods, one module each, all with one signature (as the integrator backends).

    iterate(run: Run, task: SecondaryTask | None) -> Ending      (slipplan.planning.run)

``task`` is the problem's secondary task when its decay rate gamma1 is positive, else None; a
module whose ``NEEDS_TASK`` is true minimises ``run.problem.task`` itself and needs one.  Adding
a method is one module and one line here.
"""

from slipplan.registry import LazyRegistry

METHODS = LazyRegistry(__name__, {"ecsa": "ecsa", "robust": "robust", "optimal": "optimal"})
