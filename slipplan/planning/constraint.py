"""What a constraint task (obstacles, torque limit) reports about a simulated plan: a :class:`Check`.

A plan meets a constraint task only if the constraint holds at every point it is checked on: the
integrator's own accepted steps (BDF records them; ``SimulationResult.step_x``) and the
simulation's samples.  A backend that records no steps (LSODA, Radau) is checked at its samples.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

#: What each constraint task's bound is, as its config key and its unit.
BOUNDS = {
    "obstacles": ("clearance", "objective.margin", "m"),
    "torque_limit": ("|u|", "objective.torque_limit", "N m"),
}


@dataclass(frozen=True)
class Check:
    """The worst value of a constraint task's quantity over a plan, against its bound.

    ``lower``: the quantity must be >= ``bound`` (a clearance), else <= (a torque).
    """

    task: str
    worst: float
    bound: float
    t: float  # where the worst value is
    where: str  # which disc or wheel
    lower: bool

    @property
    def met(self) -> bool:
        return bool(self.worst >= self.bound if self.lower else self.worst <= self.bound)

    @property
    def by(self) -> float:
        """How far the worst value is past the bound (> 0: broken)."""
        return float(self.bound - self.worst if self.lower else self.worst - self.bound)

    @property
    def message(self) -> str:
        """One line: 'obstacles: clearance 0.012 m < objective.margin = 0.05 m (by 0.038 m) at t = ...'."""
        quantity, key, unit = BOUNDS[self.task]
        sign = ("<" if self.lower else ">") if not self.met else (">=" if self.lower else "<=")
        return f"{self.task}: {quantity} {self.worst:.4g} {unit} {sign} {key} = {self.bound:g} {unit}" + (
            f" (by {self.by:.3g} {unit}) at t = {self.t:.4g} s, {self.where}" if not self.met else ""
        )


def path_points(sim) -> tuple[np.ndarray, np.ndarray]:
    """(t, x) at the integrator's accepted steps and at the samples, in time order."""
    if sim.step_x is None:
        return sim.t, sim.x
    t = np.concatenate([sim.step_x[:, 0], sim.t])
    x = np.concatenate([sim.step_x[:, 1:], sim.x])
    order = np.argsort(t, kind="stable")
    return t[order], x[order]


def unmet(checks: list[Check]) -> str:
    """The broken checks' messages, one sentence each ('' if every one is met)."""
    return " ".join(f"{c.message}." for c in checks if not c.met)
