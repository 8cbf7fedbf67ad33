"""What every integrator backend takes and returns (one module per backend, as scipy's _ivp)."""

from __future__ import annotations

import enum
from dataclasses import dataclass, field

import numpy as np

from slipplan.model.dynamics import MODES  # noqa: F401  (re-exported: the modes of a located switch)


class SimulationStatus(enum.Enum):
    """Outcome of one simulation; each value is its message."""

    success = "Integration successful."
    work_limit = "The integrator used its step budget; raise planner.max_steps or loosen planner.rtol."
    time_limit = "The integrator used its time budget; raise planner.max_simulation_s."
    failed = "The integrator failed (step size too small, or a non-finite state)."


@dataclass(frozen=True, eq=False)
class System:
    """The augmented system of one simulation (:mod:`slipplan.simulation.augmented`) and its budgets."""

    p: np.ndarray  # the model's packed parameters
    lam: np.ndarray
    order: int  # the Fourier basis' order and base frequency
    omega: float
    n_sens: int  # columns of J (0: the state and the integrals only)
    z0: np.ndarray
    rtol: float
    atol: np.ndarray  # one per component of z
    max_steps: int
    deadline: float  # a time.perf_counter() value

    @property
    def args(self) -> tuple:
        """The compiled right-hand side's extra arguments."""
        return (self.p, self.lam, self.order, self.omega, self.n_sens)


@dataclass
class Attempt:
    """One backend's integration: z at the times t, or why it stopped."""

    t: np.ndarray
    z: np.ndarray
    status: SimulationStatus
    message: str
    stats: tuple[int, int, int] = (0, 0, 0)  # steps, rhs calls, Jacobian calls
    switches: list = field(default_factory=list)  # (time, wheel, new mode of MODES) of each located switch
    step_x: np.ndarray | None = None  # (t, x) at the start and every accepted step (BDF only), (n, 11)


class BudgetExceeded(Exception):
    """Raised inside a Python-level callback to stop an integration at its budget."""

    def __init__(self, status: SimulationStatus) -> None:
        self.status = status
