"""Reachability by planning: can the robust planner reach a cell's target on the cell's true model?

The friction bound (:mod:`slipplan.planning.reachability`) only rules targets out.  A cell is
*plannable* if ``planner.method=robust`` (Levenberg-Marquardt, :mod:`slipplan.planning.methods.robust`),
with the stored plan's planner options and no secondary task but the plan's constraint tasks (its
discs: :func:`slipplan.tracking.constraints.constraint_task`), on the true model
(:func:`slipplan.tracking.truth.true_model`), from the plan's start to its target in its horizon and
basis, started at the problem's lambda0, converges, and its verified trajectory's torques stay
within the robot's ``torque_limit``; a run that converges past the limit is run again with the
limit as a torque-limit task (:func:`slipplan.tracking.replan.limited_run`).  Then a
plan that gets there with the motors the robot has exists, which no controller is asked to beat.

The start is the problem's lambda0 (the paper's), not the stored plan: on the paper's 192 cells
both starts converge on the same 180, but from a plan of a secondary task (Table 3's 2(a) slip plan)
the robust run keeps its larger torques and, with the mass 20 % up, peaks at 3.07 N m, past the
default limit, where from lambda0 it peaks at 2.80 N m.  So lambda0 gives the planner its best
chance, and the plans of one task on one model share a run.

The noise of a cell does not enter, so one planning run serves every seed of a mismatch: a
:class:`Memo` keys each run by :func:`plannable_key`, a hash of the numbers that decide it, and
holds its outcome in a store (in memory here; on disk, shared by the matrix's chunks and kept
across an interrupt, in :mod:`slipplan.app.plannable_store`).
"""

from __future__ import annotations

import dataclasses
import hashlib
import json

import numpy as np

from slipplan.planning.objectives import constraint_tasks
from slipplan.planning.planner import plan
from slipplan.planning.problem import PlannerOptions, PlanningProblem
from slipplan.tracking.constraints import constraint_task
from slipplan.tracking.replan import limited_run
from slipplan.tracking.truth import Mismatch, true_model

METHOD = "robust"
#: Samples of the verified trajectory on which the peak torque is taken (the planner's n_output).
N_DENSE = 401
#: A change of what a stored outcome means changes every key.
VERSION = 1
#: The outcome's fields, as a cell's columns (``plannable`` itself follows from them and the limit).
FIELDS = ("plannable_status", "plannable_error", "plannable_peak_torque")


def planning_run(problem: PlanningProblem, options: PlannerOptions, mismatch: Mismatch):
    """(problem, options) of the robust planner on the true model of ``mismatch``: the plan's start,
    target, horizon, basis and lambda0, no secondary task (gamma1 0: the options of every task agree)
    but the plan's constraint tasks, at their own rates."""
    truth = true_model(problem.model, mismatch)
    task = constraint_task(problem.task)  # a plan's discs bound where it may go
    run = PlanningProblem(truth, problem.x0, problem.target, problem.basis, problem.lambda0, task=task)
    gamma1 = 0.0 if task is None else None  # None: the constraint task's own rate
    robust = dataclasses.replace(options, method=METHOD, stop_rule="first", decay=(options.decay[0], gamma1))
    return run, robust


def plannable_key(problem: PlanningProblem, options: PlannerOptions) -> str:
    """A hash of every number the robust run of :func:`planning_run` depends on: the true model's
    packed parameters, start, target, order, horizon, lambda0 and the planner options."""
    numbers = {
        "version": VERSION,
        "model": [float(v) for v in problem.model.pack()],
        "x0": [float(v) for v in problem.x0],
        "target": [float(v) for v in problem.target],
        "order": problem.basis.order,
        "horizon": float(problem.basis.horizon),
        "lambda0": [float(v) for v in problem.lambda0],
        "options": dataclasses.asdict(options),
        "n_dense": N_DENSE,
        **constraint_numbers(problem.task),
    }
    return hashlib.sha256(json.dumps(numbers, sort_keys=True).encode()).hexdigest()[:16]


def constraint_numbers(task) -> dict:
    """The numbers of a plan's constraint tasks (the discs, their margin; the torque limit); {} without."""
    numbers = {}
    for t in constraint_tasks(task):
        if hasattr(t, "obstacles"):
            numbers["obstacles"] = [[float(v) for v in d] for d in t.obstacles] + [[float(t.margin)]]
        if hasattr(t, "limit"):
            numbers["torque_limit_task"] = float(t.limit)
    return numbers


def plan_outcome(problem: PlanningProblem, options: PlannerOptions) -> dict:
    """The robust run's status, final error and peak |u_i| over its verified trajectory (NaN if it
    has none), and its lambda."""
    result = plan(problem, options, n_output=N_DENSE)
    traj = result.trajectory
    peak = float(np.max(np.abs(traj.u))) if traj is not None and traj.success else float("nan")
    return {
        "plannable_status": result.status.name,
        "plannable_error": float(result.final_error),
        "plannable_peak_torque": peak,
        "lambda": [float(v) for v in result.lam],
    }


def is_plannable(outcome: dict, torque_limit: float) -> bool:
    """Converged, and its peak torque within ``torque_limit``."""
    return outcome["plannable_status"] == "converged" and outcome["plannable_peak_torque"] <= torque_limit


class Memo:
    """Each robust run once: its outcome by :func:`plannable_key` from ``store`` (an object with
    ``get(key) -> dict | None`` and ``put(key, outcome)``; a dict of its own by default), planned and
    put there when missing.  ``planned`` counts the runs this memo made."""

    def __init__(self, store=None):
        self.store = _Dict() if store is None else store
        self.planned = 0

    def columns(self, problem: PlanningProblem, options: PlannerOptions, mismatch: Mismatch) -> dict:
        """The ``plannable`` columns of cell ``mismatch`` of a plan of ``problem`` made with ``options``."""
        run, robust = planning_run(problem, options, mismatch)
        limit = run.model.robot.torque_limit
        outcome = self.outcome(run, robust)
        past = outcome["plannable_status"] == "converged" and outcome["plannable_peak_torque"] > limit
        if past and (again := limited_run(run, robust, limit)) is not None:  # again, within the limit
            outcome = self.outcome(*again)
        return {"plannable": is_plannable(outcome, limit), **{f: outcome[f] for f in FIELDS}}

    def outcome(self, run: PlanningProblem, robust: PlannerOptions) -> dict:
        """:func:`plan_outcome` of (``run``, ``robust``), from the store or planned and put there."""
        key = plannable_key(run, robust)
        outcome = self.store.get(key)
        if outcome is None or any(f not in outcome for f in FIELDS):
            outcome = plan_outcome(run, robust)
            self.planned += 1
            self.store.put(key, outcome)
        return outcome


class _Dict:
    def __init__(self):
        self.values = {}

    def get(self, key):
        return self.values.get(key)

    def put(self, key, outcome):
        self.values[key] = outcome
