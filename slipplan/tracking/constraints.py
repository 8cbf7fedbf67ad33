"""A plan's constraint tasks in closed loop: the discs its re-plans, nmpc steps and trials keep clear of.

A plan made with the obstacle task (``objective=obstacles``, or a stack holding it: Eq. 23) keeps
its discs in closed loop too.  :func:`constraint_task` is the part of the plan's task a re-plan
carries (its constraint tasks, obstacles and torque limit, without energy or slip: a re-plan is
about reaching the target), and :func:`with_torque_limit` adds the limit in force to them;
:func:`clearance` is the smallest d_k(t) - margin over a path's
samples, the tracking table's ``min_clearance`` (>= 0: the margin kept; NaN: the plan has no disc);
:func:`clearing_step` is the obstacle task's step that an nmpc step
(:mod:`slipplan.tracking.controllers.nmpc`) takes in the null space of its terminal task.
"""

from __future__ import annotations

import numpy as np

from slipplan.planning.objectives import constraint_tasks
from slipplan.planning.obstacles import clearances, obstacle_task
from slipplan.planning.stack import DEPENDENT, TaskStack
from slipplan.planning.torque import TorqueLimitTask


def constraint_task(task):
    """The constraint tasks of ``task`` (a task, a stack or None), in their priority order: None, the
    one task, or a :class:`TaskStack` of them with their own decay rates."""
    kept = constraint_tasks(task)
    if not kept or kept == [task]:
        return kept[0] if kept else None
    rates = dict(zip(map(id, task.tasks), task.decays, strict=True))
    return TaskStack(kept, [rates[id(t)] for t in kept])


def with_torque_limit(task, limit: float):
    """The constraint tasks of ``task`` (None, one task or a stack) with |u_i| <= ``limit`` as a
    :class:`~slipplan.planning.torque.TorqueLimitTask` below them, or the tightened bound of the one
    they have; ``task`` itself where they already keep ``limit``."""
    kept = constraint_task(task)
    members = constraint_tasks(kept)
    own = [t for t in members if isinstance(t, TorqueLimitTask)]
    if own and all(t.limit <= limit for t in own):
        return task
    rates = list(getattr(kept, "decays", [kept.decay] if kept is not None else []))
    tasks = [TorqueLimitTask(min(t.limit, limit)) if isinstance(t, TorqueLimitTask) else t for t in members]
    if not own:
        tasks, rates = [*tasks, TorqueLimitTask(limit)], [*rates, TorqueLimitTask.decay]
    return tasks[0] if len(tasks) == 1 else TaskStack(tasks, rates)


def clearance(xy: np.ndarray, task) -> float:
    """min over the points ``xy`` (n, 2) and the discs of d_k - margin [m] (NaN: ``task`` has no disc)."""
    obstacles = obstacle_task(task)
    if obstacles is None or not len(xy):
        return float("nan")
    return float(np.min(clearances(np.asarray(xy)[:, :2], obstacles.obstacles)) - obstacles.margin)


def unknown_clearance(task) -> float:
    """The clearance of a path that could not be predicted: -inf (not clear) with discs, else NaN."""
    return -np.inf if obstacle_task(task) is not None else float("nan")


def clear_enough(value: float, before: float = np.inf) -> bool:
    """A clearance ``value`` (:func:`clearance`) keeps the margin, or is no smaller than ``before``
    (a path already inside the margin may not go deeper); True for NaN (no disc)."""
    return bool(np.isnan(value) or value >= min(0.0, before))


def keeps_clear(xy: np.ndarray, task) -> bool:
    """The points ``xy`` keep the margin of ``task``'s discs (True without discs)."""
    return clear_enough(clearance(xy, task))


def clearing_step(value: float, row: np.ndarray, null: np.ndarray, step: np.ndarray) -> np.ndarray:
    """d = -null 1J^T (1K + 1J step) / (1J null 1J^T): the obstacle task's step (``value`` 1K, ``row``
    1J) in the null space ``null`` of the task above, that to first order clears what ``step`` leaves
    of 1K; zero where nothing is left or the null space keeps almost none of 1J (``DEPENDENT``)."""
    left = value + float(row @ step)
    projected = null @ row
    kept = float(row @ projected)
    if not (value > 0 and left > 0 and kept > DEPENDENT * float(row @ row)):
        return np.zeros_like(row)
    return -left * projected / kept
