"""Open-loop robustness of a plan: its lambda driven on another surface or robot.

A plan is a reference for a closed loop the paper leaves to later work; run
open loop it shows how far the end point drifts when the model is wrong.
``execute`` simulates a stored lambda, without re-planning, on a changed model
and reports the terminal errors and the four integrals of Table 3.  A parameter error is a
:class:`~slipplan.tracking.truth.Mismatch`, applied and named as in closed-loop tracking.
"""

from __future__ import annotations

import math

import numpy as np

from slipplan.model.dynamics import output
from slipplan.model.surfaces import SURFACES
from slipplan.planning.problem import PlanningProblem
from slipplan.simulation.simulate import IntegratorOptions, simulate
from slipplan.tracking.truth import Mismatch, true_model

#: The parameter errors of the nominal surface and robot, each alone: label -> mismatch.
PERTURBATIONS = {
    m.label(): m
    for m in (
        Mismatch(mass_factor=0.9),
        Mismatch(mass_factor=1.1),
        Mismatch(c1_factor=0.9),
        Mismatch(c1_factor=1.1),
        Mismatch(lateral_attenuation=0.90),  # the far end of the paper's (0.9, 0.95) from 0.94
        Mismatch(wheel_load_split=0.45),
    )
}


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
    for name in SURFACES:
        model = true_model(problem.model, Mismatch(surface=name))
        rows.append({"executed_surface": name, "perturbation": "none", **execute(problem, lam, model)})
    for perturbation, mismatch in PERTURBATIONS.items():
        model = true_model(problem.model, mismatch)
        rows.append(
            {
                "executed_surface": problem.model.surface.name,
                "perturbation": perturbation,
                **execute(problem, lam, model),
            }
        )
    return rows
