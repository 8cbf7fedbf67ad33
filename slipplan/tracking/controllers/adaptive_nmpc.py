"""``adaptive_nmpc``: :mod:`~slipplan.tracking.controllers.nmpc` with its model estimator on.

The same controller and keys as ``nmpc``; only ``adapt`` defaults to true: the prediction model's
friction scale and mass are estimated from the measured velocities at every sample.
"""

from __future__ import annotations

from dataclasses import dataclass

from slipplan.tracking.controllers import nmpc

LABEL = "adaptive_nmpc"  # as the figures and tables print it
Controller = nmpc.Controller
STATELESS = nmpc.STATELESS
BOUNDS = nmpc.BOUNDS


@dataclass(frozen=True)
class Settings(nmpc.Settings):
    adapt: bool = True
