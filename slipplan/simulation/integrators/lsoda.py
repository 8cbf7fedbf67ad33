"""LSODA (ODEPACK, through :func:`scipy.integrate.odeint`): a Python call per right-hand side.

LSODA starts in its non-stiff Adams mode, and inside the stiff start-up
transient its switch to BDF can fail: it then stalls at t < 0.1 s for its whole
step budget.  Which first steps lead there depends on lambda and the
output grid, so a stalled attempt is cut short and repeated from the next of
``FIRST_STEPS`` (a fixed sequence, so the results stay deterministic).
"""

from __future__ import annotations

import warnings

import numpy as np
from scipy.integrate import ODEintWarning, odeint

from slipplan.simulation.augmented import BAND, augmented_jacobian_banded, augmented_rhs
from slipplan.simulation.integrators.base import Attempt, SimulationStatus, System

#: LSODA's first steps [s], tried in turn after a stall (0: LSODA's own guess, sized by the first output
#: time); each attempt but the last gets STALL_BUDGET of max_steps (a dense run needs < 5,000 steps).
FIRST_STEPS = {"sparse": (0.0, 1e-10, 1e-12), "dense": (1e-10, 0.0, 1e-12)}
STALL_BUDGET = 0.1
LOCATES_SWITCHES = False  # dense grids get simulate's switch refinement
TIGHTENS_ATOL = False  # a smaller atol on the sensitivities brings back the start-up stall


def integrate(system: System, z0: np.ndarray, t_out: np.ndarray) -> Attempt:
    """z at every t_out from z0 at t_out[0]; a stalled attempt restarts from the next of FIRST_STEPS."""
    steps = FIRST_STEPS["dense" if t_out.size > 2 else "sparse"]
    for n, first_step in enumerate(steps):
        last = n == len(steps) - 1
        budget = None if last else max(1, int(STALL_BUDGET * system.max_steps))
        attempt = _lsoda(system, z0, t_out, first_step, budget)
        if attempt.status is not SimulationStatus.work_limit or last:
            break
    if n:
        attempt.message = (
            f"{attempt.message} (LSODA stalled {n}x; restarted with first step {first_step:g} s)"
        )
    return attempt


def _lsoda(system: System, z0, t_out, first_step: float = 0.0, max_steps: int | None = None) -> Attempt:
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", ODEintWarning)  # the outcome is read from infodict below
        z, info = odeint(
            augmented_rhs,
            z0,
            t_out,
            args=system.args,
            Dfun=augmented_jacobian_banded,
            ml=BAND,
            mu=BAND,
            rtol=system.rtol,
            atol=system.atol,
            mxstep=max_steps or system.max_steps,
            h0=first_step,
            full_output=True,
            tfirst=True,
        )
    stats = (int(info["nst"][-1]), int(info["nfe"][-1]), int(info["nje"][-1]))
    message = info["message"]
    if message.startswith("Excess work"):
        status = SimulationStatus.work_limit
    elif message == "Integration successful." and np.all(np.isfinite(z)):
        status = SimulationStatus.success
    else:
        status = SimulationStatus.failed
        message = message if message != "Integration successful." else "the state became non-finite"
    return Attempt(t_out, z, status, f"LSODA: {message}", stats)
