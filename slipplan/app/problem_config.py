"""The planning problem of a resolved run config: the model, the start, the target, the basis and the task.

Every value is checked on the way (:mod:`slipplan.validation`); an error names its dotted key.
"""

from __future__ import annotations

import numpy as np

from slipplan.model.basis import FourierBasis
from slipplan.model.params import SlipModel
from slipplan.model.robot import Robot
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.planning.objectives import make_task
from slipplan.planning.obstacles import checked_obstacles, inside_a_margin, obstacle_task
from slipplan.planning.problem import PlanningProblem
from slipplan.validation import check, check_each, require


def lambda0_vector(b: dict, n_per_input: int) -> np.ndarray:
    if b["lambda0"] is not None:
        return np.asarray(check_each("basis.lambda0", b["lambda0"], size=2 * n_per_input), dtype=float)
    head = check_each("basis.lambda0_head", b["lambda0_head"])[:n_per_input]
    tail = check("basis.lambda0_tail", b["lambda0_tail"])
    per = head + [tail] * (n_per_input - len(head))
    return np.tile(np.asarray(per, dtype=float), 2)


def slip_model(d: dict) -> SlipModel:
    """The robot, the surface and the ``model`` section of the resolved config ``d``."""
    surface = Surface(**d["surface"])
    known = SURFACES.get(surface.name)
    for name in ("c1", "c2", "c3"):
        require(
            known is None or getattr(known, name) == getattr(surface, name),
            f"surface.{name}",
            f"{surface.name!r} is Table 2's surface with {name} = {getattr(known, name, None)}; "
            "give a custom surface its own surface.name",
        )
    md = dict(d["model"], energy_weight=tuple(d["model"]["energy_weight"]))
    return SlipModel(robot=Robot(**d["robot"]), surface=surface, **md)


def planning_problem(d: dict) -> PlanningProblem:
    """The problem of the resolved config ``d``: model, start, target, basis, lambda0 and task."""
    sc, b = d["scenario"], d["basis"]
    check_each("scenario.start_pose", sc["start_pose"], size=3)
    check_each("scenario.start_velocity", sc["start_velocity"], size=5)
    model = slip_model(d)
    basis = FourierBasis(b["order"], sc["T"])
    x, y, th = sc["start_pose"]
    x0 = np.array([x, y, model.robot.half_axle * th, 0.0, 0.0, *sc["start_velocity"]], dtype=float)
    target = np.asarray(check_each("scenario.target", sc["target"], size=3), dtype=float)
    task = secondary_task(d, model)
    discs = obstacle_task(task)  # a re-plan's start may lie within a margin, a config's may not
    inside = inside_a_margin(discs, x0, "start", "scenario.start_pose") if discs is not None else ""
    require(not inside, "scenario.start_pose", inside)
    return PlanningProblem(model, x0, target, basis, lambda0_vector(b, basis.n_per_input), task)


def secondary_task(d: dict, model: SlipModel):
    """The ``objective`` section's task (None for "none"), with the scenario's discs."""
    ob = d["objective"]
    obstacles = checked_obstacles(d["scenario"].get("obstacles") or [])  # checked with any objective
    for key in ("tasks", "decays"):
        require(
            ob["name"] == "stack" or not ob.get(key),
            f"objective.{key}",
            f"applies to objective=stack only, not objective={ob['name']}",
        )
    limit = model.robot.torque_limit if ob.get("torque_limit") is None else ob["torque_limit"]
    return make_task(
        ob["name"],
        model.energy_weight,
        obstacles=obstacles,
        margin=ob.get("margin", 0.05),
        torque_limit=limit,
        tasks=ob.get("tasks") or [],
        decays=ob.get("decays"),
    )


def ignored_discs(d: dict) -> str | None:
    """What to warn of where the resolved config ``d`` has discs (``scenario.obstacles``) but its
    objective no obstacle task, so that its plan does not keep clear of them (None: nothing)."""
    ob, discs = d["objective"], d["scenario"].get("obstacles") or []
    tasks = (ob.get("tasks") or []) if ob["name"] == "stack" else [ob["name"]]
    if not len(discs) or "obstacles" in tasks:
        return None
    return (
        f"scenario.obstacles: objective={ob['name']} has no obstacle task, so this plan ignores its "
        f"{len(discs)} disc(s) (objective=obstacles, or a stack with obstacles, keeps clear of them)"
    )
