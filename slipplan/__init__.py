"""slipplan: motion planning of a wheeled mobile robot whose wheels slip (Zadarnowska 2016).

docs/api.md is the guide to this API, with a runnable example of each part.  The public API,
importable from here (each name is loaded on first use, so that ``import slipplan`` and the
command-line tools start fast):

    plan, PlanningProblem, PlannerOptions, PlanResult, Status     slipplan.planning
    simulate, IntegratorOptions, SimulationResult                 slipplan.simulation.simulate
    SlipModel, Robot, PIONEER_2DX, Surface, SURFACES, FourierBasis  slipplan.model
    EnergyTask, SlipTask                                          slipplan.planning.objectives

Closed-loop tracking of a plan is :mod:`slipplan.tracking` (``sample_plan``, ``CONTROLLERS``,
``true_model``, ``closed_loop``); :func:`slipplan.app.compose.experiment_spec` gives a paper
run's problem and options as the ``slipplan`` command composes them.

The layers, bottom first: ``model`` (robot, surfaces, slip, dynamics, basis), ``simulation``
(augmented system, integrators, switches), ``planning`` (problem, methods, objectives),
``analysis`` (paper values, Table 3, calibration, robustness), ``app`` (Hydra, files,
workflow, command lines) and ``figures``.
"""

from __future__ import annotations

from slipplan.registry import lazy_attributes

_PUBLIC = {
    "plan": "slipplan.planning.planner",
    "PlanningProblem": "slipplan.planning.problem",
    "PlannerOptions": "slipplan.planning.problem",
    "PlanResult": "slipplan.planning.problem",
    "Status": "slipplan.planning.problem",
    "simulate": "slipplan.simulation.simulate",
    "IntegratorOptions": "slipplan.simulation.simulate",
    "SimulationResult": "slipplan.simulation.simulate",
    "SlipModel": "slipplan.model.params",
    "Robot": "slipplan.model.robot",
    "PIONEER_2DX": "slipplan.model.robot",
    "Surface": "slipplan.model.surfaces",
    "SURFACES": "slipplan.model.surfaces",
    "FourierBasis": "slipplan.model.basis",
    "EnergyTask": "slipplan.planning.objectives",
    "SlipTask": "slipplan.planning.objectives",
}
__all__ = sorted(_PUBLIC)


__getattr__ = lazy_attributes(__name__, _PUBLIC)
