"""The axes of the mismatch matrix (config section ``matrix``) and the cells they make on one plan.

Each mismatch is applied alone: the nominal model, then each axis value; every one noise-free,
then once per seed with noise.  Light (no simulation), so that the config can be checked from it.
"""

from __future__ import annotations

from dataclasses import dataclass, replace

from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.truth import Mismatch


@dataclass(frozen=True)
class Matrix:
    """The axes of the mismatch matrix (config section ``matrix``); each mismatch is applied alone."""

    controllers: tuple[str, ...]
    surfaces: tuple[str, ...]  # true surfaces besides the plan's own
    mass_factor: tuple[float, ...]
    lateral_attenuation: tuple[float, ...]
    c1_factor: tuple[float, ...]
    contact_speed_eps: tuple[float, ...]
    position_noise: float  # sigma of the noisy runs [m]
    heading_noise: float  # [rad]
    seeds: tuple[int, ...]  # one noisy run per seed, besides the noise-free one
    trials: int = 1  # trials of each controller that learns across them (tracking.trials), noise-free cells


def mismatches(matrix: Matrix, plan_surface: str) -> list[Mismatch]:
    """The nominal model, then each axis value alone (the plan's own surface is not repeated)."""
    out = [Mismatch()]
    out += [Mismatch(surface=s) for s in matrix.surfaces if s != plan_surface]
    out += [Mismatch(mass_factor=v) for v in matrix.mass_factor]
    out += [Mismatch(lateral_attenuation=v) for v in matrix.lateral_attenuation]
    out += [Mismatch(c1_factor=v) for v in matrix.c1_factor]
    out += [Mismatch(contact_speed_eps=v) for v in matrix.contact_speed_eps]
    return out


def noise_options(matrix: Matrix, base: TrackingOptions) -> list[TrackingOptions]:
    """The noise-free options with the matrix's trials, then one noisy copy per seed (one trial)."""
    noisy = [
        replace(
            base, position_noise=matrix.position_noise, heading_noise=matrix.heading_noise, seed=s, trials=1
        )
        for s in matrix.seeds
    ]
    return [replace(base, position_noise=0.0, heading_noise=0.0, seed=0, trials=matrix.trials), *noisy]
