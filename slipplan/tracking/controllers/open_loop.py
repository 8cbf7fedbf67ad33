"""``open_loop``: the reference's held torque u_k, whatever is measured (the baseline)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from slipplan.tracking.reference import SampledReference

LABEL = "open_loop"  # as the figures and tables print it
STATELESS = True  # control() depends on its arguments only: one Controller serves every closed loop
BOUNDS: dict = {}  # no settings


@dataclass(frozen=True)
class Settings:
    """open_loop has no settings."""


class Controller:
    def __init__(self, reference: SampledReference, settings: Settings = Settings()) -> None:
        self.reference = reference

    def control(self, k: int, j: int, x_measured: np.ndarray) -> np.ndarray:
        return self.reference.u[k]
