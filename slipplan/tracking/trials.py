"""Learning across trials (the paper's Iterative Learning Control, Sect. 1): ``tracking.trials``.

Trial 1 drives the plan.  After trial j the model is identified over the whole of it: the
identification of :mod:`slipplan.tracking.identification` with a window of every measured
interval.  Trial j+1 drives a plan re-made from the start on that model: the robust planner from
x0 to the target in the plan's basis with the plan's constraint tasks (its discs:
:mod:`slipplan.tracking.constraints`), warm-started from trial j's plan, brought to the sample grid
with the same hold.  A controller that learns within a trial (``learning``) starts trial j+1 with
the identified model as its nominal one.  The peak friction an identification falls back to where
its intervals do not show the peak (:mod:`slipplan.tracking.identification`) stays the first
trial's plan's in every trial (the re-made reference's ``believed_peak``), not the one identified
over the trial before: a trial whose wheels slide in MuJoCo can identify less friction than the
floor gives, and a later trial must be able to find it again.
A re-plan past the torque limit is planned again with the limit as a torque-limit task.
If the re-plan does not converge within the torque limit, it is tried again from the task's own
lambda0, and if that fails too, trial j+1 drives trial j's plan again.
From trial 3 on, the re-made plan also aims past the target by what the trial before still missed
(y_d - (y_j(T) - y_d) for the target of trial j: the classic ILC update of the aim), since trial
j's plan was already made on an identified model and what it misses is what that model does not
capture.  The trials stop once one ends within the planner's tol of the target (|y(T) - y_d|):
the later ones are not driven.  When the controller identified the ground itself, its last estimate names the
surface and only the refinement runs over the whole trial.
"""

from __future__ import annotations

import dataclasses

import numpy as np

from slipplan.model.dynamics import output
from slipplan.planning.problem import PlannerOptions
from slipplan.tracking.constraints import constraint_task, keeps_clear
from slipplan.tracking.identification import Identifier, Interval, learned_model
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.plant import as_plant
from slipplan.tracking.reference import SampledReference
from slipplan.tracking.replan import limited_run, robust_reference

EXCITATION = 1e-12  # (m/s)^2 per interval: as the learning controller's default


def identified_model(reference: SampledReference, loop, named=None):
    """The model identified over every measured interval of ``loop`` (None: no surface told apart).

    ``named``: the estimate the trial's controller ended with, if it identifies the ground; the bank's
    decision is then its surface, and only the refinement runs over the trial."""
    n = loop.u.shape[0]
    if n < 2:
        return None
    nominal = reference.problem.model
    identifier = Identifier(nominal, reference.sample_period, reference.options, n - 1, EXCITATION, n - 1,
                            believed_peak=reference.planned_peak)  # fmt: skip
    if named is not None and named.surface is not None:
        identifier.settle_on(named.surface, named.mass_factor)
    for k in range(1, n):
        identifier.update(Interval(loop.measured[k - 1], loop.u[k - 1], loop.measured[k]))
    estimate = identifier.estimate
    return None if estimate.surface is None else learned_model(nominal, estimate)


def next_reference(reference: SampledReference, loop, tol: float, named=None, aim=None, start=None):
    """Trial j+1's reference from trial j's (``reference``) and its closed loop (module docstring);
    ``named`` as :func:`identified_model`'s; ``aim``: the target the new plan aims at (None: the
    reference's); ``start``: a second warm start (the task's own lambda0), tried where the plan
    from trial j's does not converge within the torque limit."""
    model = identified_model(reference, loop, named)
    if model is None:
        return reference
    target = reference.problem.target if aim is None else aim
    task = constraint_task(reference.problem.task)  # the discs the plan keeps, not its energy or slip
    problem = dataclasses.replace(reference.problem, model=model, task=task, target=target)
    for lambda0 in (reference.lam, *([] if start is None else [start])):
        new = _planned(dataclasses.replace(problem, lambda0=lambda0), reference, tol)
        if new is not None:
            return dataclasses.replace(new, believed_peak=reference.planned_peak)
    return reference


def _planned(problem, reference: SampledReference, tol: float) -> SampledReference | None:
    """The robust plan of ``problem`` on the reference's grid, or None if it does not converge within
    the torque limit and the margin of its discs; a plan past the limit is planned again with the
    limit as a torque-limit task (:func:`slipplan.tracking.replan.limited_run`)."""
    limit = reference.problem.model.robot.torque_limit
    options = PlannerOptions(method="robust", tol=tol, simulation=reference.options)
    new = _sampled(problem, options, reference)
    past = new is not None and float(np.max(np.abs(new.u))) > limit
    if past and (again := limited_run(problem, options, limit)) is not None:
        new = _sampled(*again, reference)
    if new is None:
        return None
    clear = keeps_clear(new.x[:, :2], problem.task)  # its discs' margin at every sample
    return new if float(np.max(np.abs(new.u))) <= limit and clear else None


def _sampled(problem, options: PlannerOptions, reference: SampledReference) -> SampledReference | None:
    """The robust plan of ``problem`` on the reference's grid (None: it does not converge there, or
    its sampled reference fails on the identified model)."""
    result, _, new, *_ = robust_reference(problem, options, reference.sample_period, reference.hold)
    return new if result.converged else None


def trial_loops(reference: SampledReference, controller_of, plant, options, tol: float) -> list:
    """[(reference, controller, closed loop)] of ``options.trials`` trials (module docstring).

    ``controller_of(reference)`` builds a trial's controller on its reference; ``plant`` is a plant
    or a true model (:func:`slipplan.tracking.plant.as_plant`)."""
    model = as_plant(plant, reference.options).model  # the true model, for the output y = k(w)
    out, target, aim, start = [], reference.problem.target, None, reference.problem.lambda0
    for trial in range(options.trials):
        if trial:
            _, last, loop = out[-1]
            if trial > 1:  # the plan was made on an identified model: what it still misses, it aims past
                aim = reference.problem.target - (output(loop.x[-1], model.pack()) - target)
            estimates = getattr(last, "estimates", None)
            named = estimates[-1] if estimates else None
            reference = next_reference(reference, loop, tol, named, aim, start)
        controller = controller_of(reference)
        loop = closed_loop(reference, controller, plant, options)
        out.append((reference, controller, loop))
        if end_error(target, loop, model) < tol:  # it got there: the trials stop
            break
    return out


def end_error(target: np.ndarray, loop, model) -> float:
    """|y(T) - y_d| of a closed loop (the measured end pose; noise-free: the true one)."""
    return float(np.linalg.norm(output(loop.x[-1], model.pack()) - target))
