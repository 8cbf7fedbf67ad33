"""Learning across trials (the paper's Iterative Learning Control, Sect. 1): ``tracking.trials``.

Trial 1 drives the plan.  After trial j the model is identified over the whole of it: the
identification of :mod:`slipplan.tracking.identification` with a window of every measured
interval.  Trial j+1 drives a plan re-made from the start on that model: the robust planner from
x0 to the target in the plan's basis, warm-started from trial j's plan, brought to the sample grid
with the same hold.  A controller that learns within a trial (``learning``) starts trial j+1 with
the identified model as its nominal one.
If the re-plan does not converge within the torque limit, trial j+1 drives trial j's plan again.
The trials stop once one ends within the planner's tol of the target (|y(T) - y_d|): the later
ones are not driven.  When the controller identified the ground itself, its last estimate names the
surface and only the refinement runs over the whole trial.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.planner import plan
from slipplan.planning.problem import PlannerOptions
from slipplan.tracking.identification import Identifier, Interval, learned_model
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.reference import SampledReference, sample_plan

EXCITATION = 1e-12  # (m/s)^2 per interval: as the learning controller's default


def identified_model(reference: SampledReference, loop, named=None):
    """The model identified over every measured interval of ``loop`` (None: no surface told apart).

    ``named``: the estimate the trial's controller ended with, if it identifies the ground; the bank's
    decision is then its surface, and only the refinement runs over the trial."""
    n = loop.u.shape[0]
    if n < 2:
        return None
    nominal = reference.problem.model
    identifier = Identifier(nominal, reference.sample_period, reference.options, n - 1, EXCITATION)
    if named is not None and named.surface is not None:
        identifier.settle_on(named.surface, named.mass_factor)
    for k in range(1, n):
        identifier.update(Interval(loop.measured[k - 1], loop.u[k - 1], loop.measured[k]))
    estimate = identifier.estimate
    return None if estimate.surface is None else learned_model(nominal, estimate)


def next_reference(reference: SampledReference, loop, tol: float, named=None) -> SampledReference:
    """Trial j+1's reference from trial j's (``reference``) and its closed loop (module docstring);
    ``named`` as :func:`identified_model`'s."""
    model = identified_model(reference, loop, named)
    if model is None:
        return reference
    problem = dataclasses.replace(reference.problem, model=model, lambda0=reference.lam, task=None)
    options = PlannerOptions(method="robust", tol=tol, simulation=reference.options)
    result = plan(problem, options, n_output=0)
    if not result.converged:
        return reference
    try:
        new = sample_plan(problem, result.lam, reference.sample_period, reference.hold, tol=tol,
                          options=reference.options)  # fmt: skip
    except RuntimeError:  # the sampled reference failed on the identified model
        return reference
    limit = reference.problem.model.robot.torque_limit
    return new if float(np.max(np.abs(new.u))) <= limit else reference


def trial_loops(reference: SampledReference, controller_of, plant, options, tol: float) -> list:
    """[(reference, controller, closed loop)] of ``options.trials`` trials (module docstring).

    ``controller_of(reference)`` builds a trial's controller on its reference."""
    out = []
    for trial in range(options.trials):
        if trial:
            _, last, loop = out[-1]
            estimates = getattr(last, "estimates", None)
            reference = next_reference(reference, loop, tol, estimates[-1] if estimates else None)
        controller = controller_of(reference)
        loop = closed_loop(reference, controller, plant, options)
        out.append((reference, controller, loop))
        if end_error(reference, loop, plant) < tol:  # it got there: the trials stop
            break
    return out


def end_error(reference: SampledReference, loop, plant) -> float:
    """|y(T) - y_d| of a closed loop (the measured end pose; noise-free: the true one)."""
    return float(np.linalg.norm(output(loop.x[-1], plant.pack()) - reference.problem.target))
