"""The mismatch matrix: each plan driven in closed loop by every controller on every true model.

A *cell* is (plan, mismatch, noise seed); every controller of the matrix drives it from the same
sampled reference, out of reach or not.  :func:`cell_rows` returns one row per controller with the
terminal errors, the tracking errors, the integrals, the torques (peak, limit, saturation), the
controller's wall time per sample and the count of its own simulations that failed
(``failures``), the cell's reachability (``reachable``: the friction bound; ``plannable``: the
robust planner gets there within the torque limit, :mod:`slipplan.analysis.plannable`) and, beside
each, the cell's open-loop terminal error.  The applied torques of each closed loop are returned
too, so that every run can be replayed open loop.
:func:`track_plan` drives every cell of the matrix (:mod:`slipplan.analysis.mismatch_matrix`)
on one stored plan, and :func:`trajectory_frame` gives each closed loop's samples as a table.
"""

from __future__ import annotations

import dataclasses
import json
import logging
import math

import numpy as np
import pandas as pd

from slipplan.analysis.mismatch_matrix import mismatches, noise_options
from slipplan.analysis.plannable import Memo
from slipplan.model.dynamics import output
from slipplan.planning.problem import PlannerOptions
from slipplan.planning.reachability import max_acceleration, out_of_reach
from slipplan.tracking.constraints import clearance
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.loop import closed_loop, limited_problem
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.plant import PlantChoice, make_plant
from slipplan.tracking.reference import SampledReference, held_error, sample_plan
from slipplan.tracking.trials import trial_loops
from slipplan.tracking.truth import Mismatch, true_model

log = logging.getLogger("slipplan.tracking")

BASELINE = "open_loop"


def peak_acceleration(reference: SampledReference) -> float:
    """The largest planar acceleration [m/s^2] of the sampled reference (mean over each interval)."""
    dv = np.diff(reference.x[:, 5:7], axis=0) / reference.sample_period
    return float(np.max(np.hypot(dv[:, 0], dv[:, 1])))


def build_controllers(reference: SampledReference, settings: dict) -> dict:
    """name -> factory(reference) of a controller: a stateless one (and its gains) on ``reference`` is
    built once; a stateful one afresh for each closed loop, on the reference it is given (a trial's)."""
    factories = {}
    for name, chosen in settings.items():
        module = CONTROLLERS[name]
        if module.STATELESS:
            built = module.Controller(reference, chosen)
            factories[name] = lambda _reference, built=built: built
        else:
            factories[name] = lambda on, module=module, chosen=chosen: module.Controller(on, chosen)
    return factories


def loop_metrics(reference: SampledReference, loop, plant_p: np.ndarray, target=None) -> dict:
    """Terminal and tracking errors, integrals, torques (peak, limit, saturation), wall time and the
    smallest clearance of the plan's discs minus their margin (NaN: no disc) of one closed loop;
    ``target``: the task's y_d where the reference aims elsewhere (a later trial)."""
    target = reference.problem.target if target is None else target
    y = output(loop.x[-1], plant_p)
    reached = loop.t.size - 1
    pose = loop.x[:, :2] - reference.x[: reached + 1, :2]
    distance = np.hypot(pose[:, 0], pose[:, 1])
    wall_ms = loop.compute_s * 1e3 if loop.compute_s.size else np.full(1, np.nan)
    return {
        "position_error": float(np.hypot(*(y[:2] - target[:2]))),
        "heading_error": float(abs(math.remainder(y[2] - target[2], 2 * math.pi))),
        "tracking_rms": float(np.sqrt(np.mean(distance**2))),
        "tracking_max": float(np.max(distance)),
        **loop.integrals,
        "peak_torque": float(np.max(np.abs(loop.u))) if loop.u.size else np.nan,
        "torque_limit": float(loop.torque_limit),
        "saturated_s": float(np.count_nonzero(loop.saturated) * reference.sample_period),
        "saturated_share": float(np.mean(loop.saturated)) if loop.saturated.size else np.nan,
        "guarded_share": float(np.mean(loop.guarded)) if loop.guarded.size else np.nan,
        "step_wall_median_ms": float(np.median(wall_ms)),
        "step_wall_p95_ms": float(np.percentile(wall_ms, 95)),
        "step_wall_max_ms": float(np.max(wall_ms)),
        "plant_lift": loop.plant_lift,
        "min_clearance": clearance(loop.x[:, :2], reference.problem.task),
    }


def cell_rows(
    reference: SampledReference,
    mismatch: Mismatch,
    options: TrackingOptions,
    factories: dict,
    plannable=None,
    physics: PlantChoice = PlantChoice(),
):
    """The rows of one cell (one per controller, each driven) and the applied torques of each closed
    loop.  ``plannable``: the cell's plannable columns (:meth:`slipplan.analysis.plannable.Memo.columns`);
    None: planned here, with the default planner options on the reference's integrator options.
    ``physics``: the plant the controllers drive (the true model's robot and surface in it); the
    reachability columns are the true model's."""
    problem = reference.problem
    plant = true_model(problem.model, mismatch)
    p = plant.pack()
    driven = plant if physics.name == "slipplan" else make_plant(physics, plant, reference.options)
    if plannable is None:
        robust = PlannerOptions(simulation=reference.options)
        plannable = Memo().columns(problem, robust, mismatch)
    cell = {
        "perturbation": physics.label(mismatch),
        **plant_columns(physics, driven),
        "truth_surface": mismatch.surface or problem.model.surface.name,
        "mass_factor": mismatch.mass_factor,
        "c1_factor": mismatch.c1_factor,
        "lateral_attenuation": plant.lateral_attenuation,
        "contact_speed_eps": plant.contact_speed_eps,
        "noisy": options.noisy,
        "seed": options.seed if options.noisy else -1,
        "reachable": not out_of_reach(plant, problem.x0, problem.target, problem.basis.horizon),
        **plannable,
        "reference_peak_acceleration": peak_acceleration(reference),
        "true_max_acceleration": max_acceleration(plant),
    }
    cell["reference_carriable"] = cell["reference_peak_acceleration"] <= cell["true_max_acceleration"]
    rows, torques = [], []
    for name, factory in factories.items():
        for trial, (trial_reference, controller, loop) in enumerate(
            _driven(name, factory, reference, driven, options)
        ):
            rows.append(
                {
                    **cell,
                    "controller": name,
                    "trial": trial + 1,
                    "status": loop.status.name,
                    **loop_metrics(trial_reference, loop, p, problem.target),
                    "controller_failures": int(getattr(controller, "failures", 0)),
                    **learned_columns(controller, reference.sample_period),
                    "message": loop.message,
                }
            )
            torques.append((name, trial_reference, loop, controller))
    open_loop = next(
        (r["position_error"] for r in rows if r["controller"] == BASELINE and r["trial"] == 1), np.nan
    )
    for row in rows:
        row["open_loop_position_error"] = open_loop
    return rows, torques


def plant_columns(physics: PlantChoice, driven) -> dict:
    """The plant a cell is driven on, and its floor's friction (MuJoCo's mu; NaN on slipplan's model)."""
    return {"plant": physics.name, "plant_friction": float(getattr(driven, "friction", np.nan))}


def track_plan(
    spec,
    lam: np.ndarray,
    summary,
    matrix,
    options: TrackingOptions,
    settings: dict,
    cells=None,
    memo=None,
    physics: PlantChoice = PlantChoice(),
):
    """The rows and trajectories of every cell of ``matrix`` on one stored plan.

    ``spec``, ``lam`` and ``summary`` are the stored run's spec, plan and summary row; ``cells``
    (a list of (mismatch, options)), if given, replaces the matrix's cells; ``memo`` (a
    :class:`~slipplan.analysis.plannable.Memo`, by default one of its own) plans each mismatch's
    plannability once; ``physics``: the plant every cell is driven on.
    """
    memo = Memo() if memo is None else memo
    problem = limited_problem(spec.problem, options)
    reference = sample_plan(
        problem,
        lam,
        options.sample_period,
        options.hold,
        tol=spec.options.tol,
        options=spec.options.simulation,
    )
    factories = build_controllers(reference, settings)
    left_error = held_error(spec.problem, lam, reference.sample_period, "left", spec.options.simulation)
    plan_cols = {
        **_plan_columns(summary),
        "sample_period": reference.sample_period,
        "hold": options.hold,
        "reference_error": reference.terminal_error,
        "left_hold_error": left_error,
    }
    rows, frames = [], []
    grid = cells or [
        (m, o) for m in mismatches(matrix, summary["surface"]) for o in noise_options(matrix, options)
    ]
    for mismatch, opts in grid:
        plannable = memo.columns(problem, spec.options, mismatch)
        cell, loops = cell_rows(reference, mismatch, opts, factories, plannable, physics)
        for row, (name, trial_reference, loop, controller) in zip(cell, loops, strict=True):
            row.update(plan_cols)
            trial = f"|trial {row['trial']}" if row["trial"] > 1 else ""
            row["run_id"] = f"{summary['run_id']}|{row['perturbation']}|{row['seed']}|{name}{trial}"
            rows.append(row)
            frame = trajectory_frame(row["run_id"], trial_reference, loop, spec.problem.model.robot.half_axle)
            frames.append(frame.assign(**estimate_columns(controller, loop.t.size)))
        log.info(
            "%s, %s, %s: %s",
            summary["experiment"],
            physics.label(mismatch),
            f"seed {opts.seed}" if opts.noisy else "no noise",  # as the rows store it: seed -1
            ", ".join(f"{r['controller']} {r['position_error']:.2e} m" for r in cell),
        )
    return rows, frames


def _plan_columns(summary) -> dict:
    return {
        "plan_run_id": summary["run_id"],
        "plan_experiment": summary["experiment"],
        "plan_surface": summary["surface"],
        "plan_final_error": float(summary["final_error"]),
    }


def _driven(name: str, factory, reference: SampledReference, plant, options: TrackingOptions) -> list:
    """[(reference, controller, closed loop)] of each trial: ``tracking.trials`` of a controller that
    learns across trials (:mod:`slipplan.tracking.trials`), one of any other."""
    if options.trials > 1 and getattr(CONTROLLERS[name], "TRIALS", False):
        return trial_loops(reference, factory, plant, options, PlannerOptions().tol)
    controller = factory(reference)
    return [(reference, controller, closed_loop(reference, controller, plant, options))]


def learned_columns(controller, sample_period: float) -> dict:
    """What a learning controller identified and re-planned (NaN, 0 and "" for any other controller)."""
    estimates, replans = getattr(controller, "estimates", []), getattr(controller, "replans", [])
    named = [k for k, e in enumerate(estimates) if e.surface is not None]
    last = estimates[-1] if named else None
    return {
        "identified_surface": last.surface if last else "",
        "identified_peak_friction": last.peak_friction if last else np.nan,
        "identified_mass_factor": last.mass_factor if last else np.nan,
        "identified_at_s": named[0] * sample_period if named else np.nan,
        "replans": sum(r.accepted for r in replans),
        "replan_log": json.dumps([dataclasses.asdict(r) for r in replans]),
    }


def estimate_columns(controller, n: int) -> dict:
    """The identification's estimate at each of the n samples (the last one holds at t = T)."""
    estimates = getattr(controller, "estimates", [])
    if not estimates:
        nan = np.full(n, np.nan)
        return {"surface_estimate": pd.array([""] * n, dtype="string"), "peak_friction_estimate": nan,
                "mass_factor_estimate": nan}  # fmt: skip
    held = [*estimates, estimates[-1]][:n]
    return {
        "surface_estimate": pd.array([e.surface or "" for e in held], dtype="string"),
        "peak_friction_estimate": np.array([e.peak_friction for e in held]),
        "mass_factor_estimate": np.array([e.mass_factor for e in held]),
    }


def trajectory_frame(run_id: str, reference, loop, half_axle: float) -> pd.DataFrame:
    """One closed loop at its samples: the true pose, the reference pose and the applied torques."""
    n = loop.t.size
    u = np.full((n, 2), np.nan)
    u[: n - 1] = loop.u
    return pd.DataFrame(
        {
            "run_id": pd.array([run_id] * n, dtype="string"),
            "k": np.arange(n),
            "t": loop.t,
            "x": loop.x[:, 0],
            "y": loop.x[:, 1],
            "theta": loop.x[:, 2] / half_axle,
            "x_ref": reference.x[:n, 0],
            "y_ref": reference.x[:n, 1],
            "theta_ref": reference.x[:n, 2] / half_axle,
            "u1": u[:, 0],
            "u2": u[:, 1],
        }
    )
