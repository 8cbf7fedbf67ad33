"""The paper's experiments and published numbers, in one place (READING.md's tables).

Used by the tests, the experiment configs and the Table 3 comparison.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from slipplan.model.robot import PIONEER_2DX

L = PIONEER_2DX.half_axle

#: Start of Figs. 3-6: theta0 = pi/2, w_dot0 = (0, 1e-6, 1e-6, 0, 0).
X0_FIG = (0.0, 0.0, L * math.pi / 2, 0.0, 0.0, 0.0, 1e-6, 1e-6, 0.0, 0.0)
#: Start of the task-priority cases (READING.md: the paper prints 11 entries).
X0_TASK = (0.0, 0.0, L * math.pi / 4, 0.0, 0.0, 0.0, 1e-4, 1e-4, 0.0, 0.0)
TARGET_PARK = (5.0, 0.0, math.pi / 2)
TARGET_TURN = (5.0, 3.0, 0.0)
LAMBDA0_FIG = (0.5, 0.01, 0.01, 0.001, 0.001)
LAMBDA0_TASK = (0.5, 0.01, 0.01, 0.001, 0.001, 0.001, 0.001)
LAMBDA0_TASK_2B = (1.5, 0.01, 0.01, 0.001, 0.001, 0.001, 0.001)


@dataclass(frozen=True)
class PaperRun:
    """One run of the paper (READING.md, 'The paper's experiments')."""

    name: str
    figure: str
    surface: str
    x0: tuple[float, ...]
    target: tuple[float, float, float]
    horizon: float
    order: int
    lambda0_per_wheel: tuple[float, ...]
    decay: tuple[float, float]
    objective: str  # "none", "energy" or "slip"
    table3_case: str | None = None


_F = dict(x0=X0_FIG, target=TARGET_PARK, horizon=4.0, order=2, lambda0_per_wheel=LAMBDA0_FIG)
_T = dict(x0=X0_TASK, order=3)

PAPER_RUNS: dict[str, PaperRun] = {
    r.name: r
    for r in (
        PaperRun("fig3", "Fig. 3", "asphalt_dry", decay=(0.5, 0.0), objective="none", **_F),
        PaperRun("fig4", "Fig. 4", "asphalt_wet", decay=(0.5, 0.0), objective="none", **_F),
        PaperRun("fig5", "Fig. 5", "cobblestones_wet", decay=(0.5, 0.0), objective="none", **_F),
        PaperRun("fig6", "Fig. 6", "snow", decay=(0.5, 0.0), objective="none", **_F),
    )
}
for _case, _fig, _srf, _tgt, _T_h, _lam, _dec, _obj in (
    ("1a", "Fig. 7", "asphalt_dry", TARGET_PARK, 6.0, LAMBDA0_TASK, (0.5, 0.01), "energy"),
    ("1b", "Fig. 8", "asphalt_dry", TARGET_TURN, 5.0, LAMBDA0_TASK, (0.5, 0.1), "energy"),
    ("2a", "Fig. 9", "asphalt_wet", TARGET_PARK, 2.0, LAMBDA0_TASK, (0.5, 2.5), "slip"),
    ("2b", "Fig. 10", "asphalt_wet", TARGET_TURN, 2.0, LAMBDA0_TASK_2B, (0.5, 2.5), "slip"),
):
    for _with in (False, True):
        _name = f"table3_{_case}" + (f"_{_obj}" if _with else "")
        PAPER_RUNS[_name] = PaperRun(
            _name,
            _fig,
            _srf,
            x0=X0_TASK,
            target=_tgt,
            horizon=_T_h,
            order=3,
            lambda0_per_wheel=_lam,
            decay=_dec,
            objective=_obj if _with else "none",
            table3_case=_case,
        )

#: Table 3 as printed, exponent signs restored (READING.md):
#: (1/2 int u^T u, int |A w_dot|^2, int v^T v, int v_dot^T v_dot).
TABLE3: dict[str, tuple[float, float, float, float]] = {
    "table3_1a": (0.42, 9.05e-4, 10.39, 13.06),
    "table3_1a_energy": (0.22, 2.66e-4, 7.46, 7.61),
    "table3_1b": (0.51, 1.70e-4, 10.30, 2.76),
    "table3_1b_energy": (0.32, 5.17e-4, 8.60, 1.74),
    "table3_2a": (5.30, 5.19, 17.36, 42.89),
    "table3_2a_slip": (5.24, 4.79, 17.49, 43.15),
    "table3_2b": (6.29, 3.17e-2, 23.56, 31.49),
    "table3_2b_slip": (6.17, 2.76e-2, 23.93, 31.93),
}


def planning_problem(name: str, **model_options):
    """The paper's run ``name`` as a (PlanningProblem, PlannerOptions) pair, stop rule ``first``."""
    import numpy as np

    from slipplan.model.basis import FourierBasis
    from slipplan.model.params import SlipModel
    from slipplan.model.surfaces import SURFACES
    from slipplan.planning.objectives import make_task
    from slipplan.planning.plan import PlannerOptions, PlanningProblem

    run = PAPER_RUNS[name]
    basis = FourierBasis(run.order, run.horizon)
    model = SlipModel(surface=SURFACES[run.surface], **model_options)
    problem = PlanningProblem(
        model,
        np.array(run.x0),
        np.array(run.target),
        basis,
        basis.repeat(run.lambda0_per_wheel),
        make_task(run.objective, model.energy_weight),
    )
    return problem, PlannerOptions(decay=run.decay, stop_rule="first")
