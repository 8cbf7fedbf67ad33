"""Radau IIA (:func:`scipy.integrate.solve_ivp`); on a dense grid it locates the switches by events.

A Python call per right-hand side; the step and time budgets are checked at every call.
Its LU factorisations run on one BLAS thread (:mod:`slipplan.simulation.blas`), so that the last
bits of a result do not depend on the machine's thread count.
"""

from __future__ import annotations

import time

import numpy as np
from scipy.integrate import solve_ivp

from slipplan.model.dynamics import N_STATE, switching_function
from slipplan.simulation.augmented import augmented_jacobian_dense, augmented_rhs
from slipplan.simulation.blas import one_thread
from slipplan.simulation.integrators.base import MODES, Attempt, BudgetExceeded, SimulationStatus, System

LOCATES_SWITCHES = True  # integrate_with_switches: solve_ivp's event location at every step
TIGHTENS_ATOL = True  # a tighter atol on the sensitivities is safe


def integrate(system: System, z0: np.ndarray, t_out: np.ndarray) -> Attempt:
    """z at every t_out from z0 at t_out[0]."""
    return _solve(system, z0, t_out, events=False)


def integrate_with_switches(system: System, z0: np.ndarray, t_out: np.ndarray) -> Attempt:
    """z at every t_out and at every switch, with the list of switches (Attempt.switches)."""
    return _solve(system, z0, t_out, events=True)


@one_thread  # its LU: the same bits at any thread count
def _solve(system: System, z0: np.ndarray, t_out: np.ndarray, events: bool) -> Attempt:
    calls = [0]
    max_calls = 10 * system.max_steps

    def rhs(t, z, *args):
        calls[0] += 1
        if calls[0] > max_calls:
            raise BudgetExceeded(SimulationStatus.work_limit)
        if time.perf_counter() > system.deadline:
            raise BudgetExceeded(SimulationStatus.time_limit)
        dz = augmented_rhs(t, z, *args)
        if not np.all(np.isfinite(dz)):  # a state far out of range: a failure, not an exception
            raise BudgetExceeded(SimulationStatus.failed)
        return dz

    try:
        sol = solve_ivp(
            rhs,
            (t_out[0], t_out[-1]),
            z0,
            method="Radau",
            t_eval=t_out,
            args=system.args,
            rtol=system.rtol,
            atol=system.atol,
            jac=augmented_jacobian_dense,
            events=_switch_events(system.p) if events else None,
        )
    except BudgetExceeded as stop:
        return Attempt(t_out[:1], z0[None, :], stop.status, f"Radau: {stop.status.value}")
    except ValueError as err:  # scipy's LU of a non-finite Jacobian
        if "infs or NaNs" not in str(err):
            raise
        return Attempt(
            t_out[:1], z0[None, :], SimulationStatus.failed, f"Radau: {SimulationStatus.failed.value}"
        )
    stats = (0, int(sol.nfev), int(sol.njev))  # solve_ivp does not report its step count
    if sol.status != 0 or not np.all(np.isfinite(sol.y)):
        return Attempt(t_out[:1], z0[None, :], SimulationStatus.failed, f"Radau: {sol.message}")
    if events:
        t, z, switches = _merge_events(sol)
        return Attempt(t, z, SimulationStatus.success, f"Radau: {sol.message}", stats, switches)
    return Attempt(sol.t, sol.y.T, SimulationStatus.success, f"Radau: {sol.message}", stats)


def _switch_events(p):
    """Event functions v_R u_f - v_We^2 of each wheel (Table 1), one per direction."""
    events = []
    for wheel in (0, 1):
        for direction in (1.0, -1.0):

            def g(t, z, *args, wheel=wheel):
                return switching_function(z[:N_STATE], p)[wheel]

            g.direction = direction
            events.append(g)
    return events


def _merge_events(sol):
    """Grid samples and switch samples in time order, with the list of (time, wheel, mode)."""
    times, states, switches = [sol.t], [sol.y.T], []
    for k, (te, ye) in enumerate(zip(sol.t_events, sol.y_events, strict=True)):
        wheel, mode = k // 2 + 1, MODES[1] if k % 2 == 0 else MODES[0]
        switches += [(float(t), wheel, mode) for t in te]
        if len(te):
            times.append(te)
            states.append(ye)
    t = np.concatenate(times)
    order = np.argsort(t, kind="stable")
    return t[order], np.concatenate(states)[order], sorted(switches)
