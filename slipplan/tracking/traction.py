"""The slip guard: no correction adds torque to a wheel that already slips past every surface's peak.

Past its peak slip the friction stays at its peak (the model's ``saturate`` tail; Eq. 4 itself
falls, and ice's curve only nears c1): more torque on a wheel that slips that much spins it faster
(or, braking, locks it harder) and buys no force.  A feedback law that meets a lagging robot with
more torque there drives the wheel to the motors' limit and keeps it there.  The guard measures
each wheel's longitudinal slip ratio,

    s_i = (r phi_dot_i - v_i) / max(|r phi_dot_i|, |v_i|, V_FLOOR),

v_i = r phi_dot_i + a_iL the forward speed of its contact point (Eq. 48's longitudinal rows): > 0
while the wheel spins faster than the ground moves, < 0 while it locks.  Where |s_i| passes both
``tracking.slip_guard`` and the reference's own slip at the sample (the paper's plans on snow run
their wheels at slip 1), and the controller asks wheel i for more torque than the reference in the
direction of its slip, wheel i gets the reference's torque.  Elsewhere the controller's torque
passes unchanged, bit for bit.
"""

from __future__ import annotations

import numpy as np

from slipplan.model.dynamics import constraint_velocities

V_FLOOR = 0.05  # m/s: below it a ratio of two small speeds says nothing (the paper's starts: 1e-6 m/s)


def slip_ratios(x: np.ndarray, p: np.ndarray) -> np.ndarray:
    """(s_1, s_2), the longitudinal slip ratio of each wheel in the state x (module docstring)."""
    _, a1, a2 = constraint_velocities(x, p)
    rim = x[8:10]
    ground = rim + np.array([a1, a2])
    return (rim - ground) / np.maximum(np.maximum(np.abs(rim), np.abs(ground)), V_FLOOR)


def guarded(
    wanted: np.ndarray, u_ref: np.ndarray, s: np.ndarray, s_ref: np.ndarray, slip_guard: float
) -> tuple[np.ndarray, np.ndarray]:
    """(the torques, which wheels were guarded): ``wanted`` with each wheel whose measured slip ratio
    ``s`` is past ``slip_guard`` and the reference's ``s_ref`` (:func:`slip_ratios`), and that is asked
    for more than the reference's torque ``u_ref`` in the direction of its slip, given ``u_ref``."""
    slipping = np.abs(s) > np.maximum(np.abs(s_ref), slip_guard)
    guard = slipping & ((wanted - u_ref) * s > 0)
    return np.where(guard, u_ref, wanted), guard


class SlipGuard:
    """:func:`guarded` at each sample of a closed loop on ``reference`` (``slip_guard`` None: off);
    the reference's slip ratios are computed once, for every sample."""

    def __init__(self, reference, slip_guard: float | None) -> None:
        self.reference, self.slip_guard = reference, slip_guard
        self.p = reference.problem.model.pack()
        self.reference_slips = None if slip_guard is None else [slip_ratios(x, self.p) for x in reference.x]

    def apply(self, wanted: np.ndarray, k: int, j: int, measured: np.ndarray) -> tuple[np.ndarray, bool]:
        """(the torques for [t_k, t_k+1), whether a wheel was guarded) from the controller's ``wanted``
        and the state ``measured`` at t_j it was sent."""
        if self.slip_guard is None:
            return wanted, False
        s = slip_ratios(measured, self.p)
        u, wheels = guarded(wanted, self.reference.u[k], s, self.reference_slips[j], self.slip_guard)
        return u, bool(np.any(wheels))


def slip_guard(options, reference, controller) -> SlipGuard:
    """The loop's guard for ``options`` (``tracking.slip_guard``), off for a controller whose torques
    follow plans of its own rather than the reference (``follows_reference`` False: ``learning``)."""
    on = getattr(controller, "follows_reference", True)
    return SlipGuard(reference, options.slip_guard if on else None)
