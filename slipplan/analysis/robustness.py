"""Open-loop robustness of a plan: its lambda driven on another surface or robot.

A plan is a reference for a closed loop the paper leaves to later work; run
open loop it shows how far the end point drifts when the model is wrong.
``execute`` simulates a stored lambda, without re-planning, on a changed model
and reports the terminal errors and the four integrals of Table 3.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np

from slipplan.model.dynamics import output
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.planning.problem import PlanningProblem
from slipplan.simulation.simulate import IntegratorOptions, simulate

#: The parameter errors of the nominal surface and robot: name -> (what changes, factor or value).
PERTURBATIONS = {
    "mass -10%": ("mass", 0.9),
    "mass +10%": ("mass", 1.1),
    "c1 -10%": ("c1", 0.9),
    "c1 +10%": ("c1", 1.1),
    "k_s 0.90": ("lateral_attenuation", 0.90),  # the far end of the paper's (0.9, 0.95) from 0.94
    "load 45/55": ("wheel_load_split", 0.45),
}


def perturbed_model(model, perturbation: str):
    """The plan's model with one of :data:`PERTURBATIONS` applied."""
    what, value = PERTURBATIONS[perturbation]
    if what == "mass":
        return dataclasses.replace(
            model, robot=dataclasses.replace(model.robot, mass=model.robot.mass * value)
        )
    if what == "c1":
        s = model.surface
        return dataclasses.replace(model, surface=Surface(f"{s.name}_c1x{value:g}", s.c1 * value, s.c2, s.c3))
    return dataclasses.replace(model, **{what: value})


def execute(problem: PlanningProblem, lam: np.ndarray, model, options=IntegratorOptions()) -> dict:
    """Run ``lam`` open loop on ``model``: terminal position and heading errors, integrals, status."""
    sim = simulate(model, problem.basis, lam, problem.x0, sensitivity=False, options=options)
    y = output(sim.x_final, model.pack()) if sim.success else np.full(3, np.nan)
    heading = math.remainder(y[2] - problem.target[2], 2 * math.pi) if sim.success else np.nan
    return {
        "status": sim.status.name,
        "position_error": float(np.hypot(*(y[:2] - problem.target[:2]))),
        "heading_error": float(abs(heading)),
        **sim.integrals,
    }


def robustness_rows(problem: PlanningProblem, lam: np.ndarray) -> list[dict]:
    """The plan on every surface of Table 2 and under every perturbation of its own surface."""
    rows = []
    for name, surface in SURFACES.items():
        model = dataclasses.replace(problem.model, surface=surface)
        rows.append({"executed_surface": name, "perturbation": "none", **execute(problem, lam, model)})
    for perturbation in PERTURBATIONS:
        model = perturbed_model(problem.model, perturbation)
        rows.append(
            {
                "executed_surface": problem.model.surface.name,
                "perturbation": perturbation,
                **execute(problem, lam, model),
            }
        )
    return rows
