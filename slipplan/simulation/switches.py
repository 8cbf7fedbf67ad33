"""Where the wheels switch between braking and driving (Table 1) on a dense simulation.

A backend that does not locate the switches itself integrates the output grid; every change of
the switching function's sign between two samples is then located by Brent's method on a local
re-integration (a switch and its reversal inside one sample interval are not seen).
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass

import numpy as np
from scipy.optimize import brentq

from slipplan.model.dynamics import N_STATE, switching_function
from slipplan.simulation.integrators.base import MODES, Attempt, BudgetExceeded, SimulationStatus, System


@dataclass(frozen=True)
class Switch:
    """A braking/driving switch of one wheel (Table 1)."""

    time: float
    wheel: int  # 1 = right, 2 = left (the paper's numbering)
    mode: str  # the new mode, "braking" or "driving"


def refine_switches(backend, system: System, attempt: Attempt) -> Attempt:
    """Locate each mode change between samples by Brent's method on x(t), re-integrated locally.

    The bracket's ends are the two samples themselves, so their signs always
    differ; a failed local re-integration fails the whole simulation.
    """
    t_grid, z, p = attempt.t, attempt.z, system.p
    g = np.array([switching_function(z[j, :N_STATE], p) for j in range(z.shape[0])])
    drive = g > 0
    found = []
    for wheel in (0, 1):
        for j in np.flatnonzero(drive[1:, wheel] != drive[:-1, wheel]):
            t0, t1 = t_grid[j], t_grid[j + 1]
            state_at = _local_states(backend, system, (t0, z[j]), (t1, z[j + 1]))

            def g_at(t, wheel=wheel, state_at=state_at):
                return switching_function(state_at(t)[:N_STATE], p)[wheel]

            try:
                ts = brentq(g_at, t0, t1, xtol=1e-12 * max(1.0, t1), rtol=1e-12)
                found.append((ts, wheel + 1, MODES[int(drive[j + 1, wheel])], state_at(ts)))
            except BudgetExceeded as stop:
                return Attempt(t_grid, z, stop.status, f"switch location: {stop.status.value}")
    if not found:
        return attempt
    t_all = np.concatenate([t_grid, [f[0] for f in found]])
    z_all = np.concatenate([z, np.array([f[3] for f in found])])
    order = np.argsort(t_all, kind="stable")
    switches = sorted((float(f[0]), f[1], f[2]) for f in found)
    return dataclasses.replace(attempt, t=t_all[order], z=z_all[order], switches=switches)


def _local_states(backend, system: System, start: tuple, end: tuple):
    """x(t) on the bracket [start[0], end[0]] by local re-integration, for Brent's method.

    Each state is integrated from the latest state already known before t (the bracket's start or
    an earlier evaluation), so Brent's iterates, which close in on the switch, each integrate a
    short stretch, and a hard stretch early in the bracket (a wheel's stick on ice,
    docs/integrators.md) is integrated once rather than at every iterate.
    """
    (t0, z0), (t1, z1) = start, end
    known = {t0: z0}

    def state_at(t):
        if t <= t0 or t >= t1:
            return z0 if t <= t0 else z1
        if t not in known:
            t_from = max(tk for tk in known if tk < t)
            local = backend(system, known[t_from], np.array([t_from, t]))
            if local.status is not SimulationStatus.success:
                raise BudgetExceeded(local.status)
            if time.perf_counter() > system.deadline:
                raise BudgetExceeded(SimulationStatus.time_limit)
            known[t] = local.z[-1]
        return known[t]

    return state_at
