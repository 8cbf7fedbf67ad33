"""The true model of a closed loop: the nominal model with its mismatch (config keys ``truth.<field>``).

The one place a model error is applied and named: the mismatch matrix of closed-loop tracking and
the open-loop robustness study (:mod:`slipplan.analysis.robustness`) both use :func:`true_model`
and :meth:`Mismatch.label`.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.validation import InvalidValue, check


@dataclass(frozen=True)
class Mismatch:
    """What the true robot and surface have that the plan's model does not.

    surface : a Table 2 surface name (None: the plan's own).
    mass_factor, c1_factor : the true m and c1 are these times the nominal ones (the inertia and
        the rest of the friction curve unchanged); the normal force follows m (F_Z = m g / 2).
    lateral_attenuation, wheel_load_split, contact_speed_eps : the true k_s, load split and
        epsilon (None: the nominal's).
    """

    surface: str | None = None
    mass_factor: float = 1.0
    c1_factor: float = 1.0
    lateral_attenuation: float | None = None
    wheel_load_split: float | None = None
    contact_speed_eps: float | None = None

    def __post_init__(self) -> None:
        if self.surface is not None and self.surface not in SURFACES:
            raise InvalidValue(
                f"truth.surface: must be one of {tuple(SURFACES)} or null, got {self.surface!r}"
            )
        check("truth.mass_factor", self.mass_factor)
        check("truth.c1_factor", self.c1_factor)
        for key in ("lateral_attenuation", "wheel_load_split", "contact_speed_eps"):
            if getattr(self, key) is not None:
                check(f"truth.{key}", getattr(self, key))

    @property
    def is_nominal(self) -> bool:
        return self == Mismatch()

    def label(self) -> str:
        """A short name of the mismatch (``none`` when nominal), e.g. ``snow``, ``mass x1.1``,
        ``c1 x0.9``, ``k_s 0.9``, ``load split 0.45``, ``eps 1e-09``; the parts joined by ``, ``."""
        parts = [self.surface] if self.surface else []
        parts += [f"mass x{self.mass_factor:g}"] if self.mass_factor != 1.0 else []
        parts += [f"c1 x{self.c1_factor:g}"] if self.c1_factor != 1.0 else []
        names = {"lateral_attenuation": "k_s", "wheel_load_split": "load split", "contact_speed_eps": "eps"}
        parts += [f"{names[k]} {getattr(self, k):g}" for k in names if getattr(self, k) is not None]
        return ", ".join(parts) or "none"


def true_model(nominal: SlipModel, mismatch: Mismatch) -> SlipModel:
    """The nominal model with ``mismatch`` applied."""
    surface = SURFACES[mismatch.surface] if mismatch.surface else nominal.surface
    if mismatch.c1_factor != 1.0:
        surface = Surface(
            f"{surface.name}_c1x{mismatch.c1_factor:g}",
            surface.c1 * mismatch.c1_factor,
            surface.c2,
            surface.c3,
        )
    robot = dataclasses.replace(nominal.robot, mass=nominal.robot.mass * mismatch.mass_factor)
    changes = {
        k: getattr(mismatch, k) for k in ("lateral_attenuation", "wheel_load_split", "contact_speed_eps")
    }
    return dataclasses.replace(
        nominal, robot=robot, surface=surface, **{k: v for k, v in changes.items() if v is not None}
    )
