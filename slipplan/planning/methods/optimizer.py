"""What an optimizer run of the optimal method returns, and the exception that ends it early."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


class EvaluationFailed(Exception):
    """Raised by the optimizer's maps when a simulation fails; ends the optimization."""


@dataclass
class OptimizerStep:
    lam: np.ndarray
    value: float
    violation: float  # |k(x(T)) - y_d|
    optimality: float  # the Lagrangian's gradient, infinity norm


@dataclass
class OptimizerResult:
    lam: np.ndarray
    value: float
    optimality: float
    gtol: float  # the optimality tolerance at the returned point: rel_tol * |grad 1K|_inf there
    iterations: int
    message: str
    stopped: str  # "" or why it stopped early: "time", or the failed evaluation's message
    steps: list[OptimizerStep] = field(default_factory=list)
    optimal: bool = False  # it stopped at the optimality test, with the constraint met
