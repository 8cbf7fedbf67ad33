"""The slip model's parameters, and their packing into the flat array the kernels read.

Every value the paper leaves open is a field here, with the default of docs/model.md.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from slipplan.model.robot import PIONEER_2DX, Robot
from slipplan.model.surfaces import SURFACES, Surface
from slipplan.validation import InvalidValue, check, check_each, require

#: What the Burckhardt curve does past its maximum (docs/model.md, "turns negative").
FRICTION_TAILS = ("saturate", "zero", "literal")

#: The diagonal of Gamma in the energy integral (Eq. 36): the model's and the energy task's default.
ENERGY_WEIGHT = (1.0, 1.0)

#: Index of each packed parameter in the array the numba kernels receive.
(
    P_HALF_AXLE,
    P_RADIUS,
    P_MASS,
    P_INERTIA,
    P_WHEEL_INERTIA,
    P_WHEEL_LOAD,
    P_LATERAL_ATTENUATION,
    P_C1,
    P_C2,
    P_C3,
    P_C4,
    P_C5,
    P_EPS,
    P_TAIL,
    P_PEAK_SLIP,
    P_PEAK_FRICTION,
    P_GAMMA1,
    P_GAMMA2,
    P_LOAD_SPLIT,
) = range(19)
N_PARAMS = 19


@dataclass(frozen=True)
class SlipModel:
    """Robot, surface and the open choices of the slip reaction force model.

    Attributes
    ----------
    wheel_load : float or None
        F_Z [N], the mean normal force of a wheel; None means m g / 2 (docs/model.md).
    wheel_load_split : float
        The share of the total normal force on wheel 1 (right): wheel 1 carries
        2 F_Z split, wheel 2 carries 2 F_Z (1 - split); 0.5 is the symmetric robot.
    lateral_attenuation : float
        k_s of Eq. 3; the paper gives (0.9, 0.95); 0.94 by the calibration criterion of
        docs/results.md ("Calibrating the open values against Table 3")
        (docs/model.md's 0.9 was a starting point).
    c4, c5 : float
        Extended Burckhardt factors of Eq. 5 [s/m] and [1/N^2]; 0 (off) by default.
    contact_speed_eps : float
        epsilon [m/s] regularising the contact speed, v_W,eps = sqrt(v_W^2 + eps^2):
        it keeps Table 1's ratios finite at v_W = 0 and blends the force frame
        from the contact-velocity frame (v_W >> eps) to the wheel frame (v_W = 0).
    friction_tail : {"saturate", "zero"}
        "saturate": mu = mu(s*) beyond the curve's maximum s*; "zero": the literal
        curve, clamped at 0 where it turns negative; "literal": Eq. 4 as printed,
        negative beyond s ~ c1/c3 (not dissipative there: for comparison only).
    energy_weight : (float, float)
        Diagonal of Gamma in the energy integral 1/2 int u^T Gamma u (Eq. 36).
    """

    robot: Robot = PIONEER_2DX
    surface: Surface = field(default_factory=lambda: SURFACES["asphalt_dry"])
    wheel_load: float | None = None
    wheel_load_split: float = 0.5
    lateral_attenuation: float = 0.94  # the calibration criterion's choice (docs/results.md)
    c4: float = 0.0
    c5: float = 0.0
    contact_speed_eps: float = 1e-8
    friction_tail: str = "saturate"
    energy_weight: tuple[float, float] = ENERGY_WEIGHT

    def __post_init__(self) -> None:
        if self.friction_tail not in FRICTION_TAILS:
            raise InvalidValue(
                f"model.friction_tail: must be one of {FRICTION_TAILS}, got {self.friction_tail!r}"
            )
        for name in ("lateral_attenuation", "c4", "c5", "contact_speed_eps"):
            check(f"model.{name}", getattr(self, name))
        if self.wheel_load is not None:
            check("model.wheel_load", self.wheel_load)
        check("model.wheel_load_split", self.wheel_load_split)
        check_each("model.energy_weight", self.energy_weight, size=2)
        require(
            self.c5 * self.max_wheel_load**2 < 1.0,
            "model.c5",
            f"c5 F_Z^2 must stay below 1 (Eq. 5), got {self.c5 * self.max_wheel_load**2:g}",
        )

    @property
    def normal_force(self) -> float:
        """F_Z [N] per wheel."""
        return self.robot.static_wheel_load if self.wheel_load is None else self.wheel_load

    @property
    def max_wheel_load(self) -> float:
        """The larger wheel's normal force [N]."""
        return 2.0 * self.normal_force * max(self.wheel_load_split, 1.0 - self.wheel_load_split)

    def pack(self) -> np.ndarray:
        """The flat float64 parameter array read by :mod:`slipplan.model.dynamics`."""
        p = np.zeros(N_PARAMS)
        rob, srf = self.robot, self.surface
        p[P_HALF_AXLE] = rob.half_axle
        p[P_RADIUS] = rob.wheel_radius
        p[P_MASS] = rob.mass
        p[P_INERTIA] = rob.inertia
        p[P_WHEEL_INERTIA] = rob.wheel_inertia
        p[P_WHEEL_LOAD] = self.normal_force
        p[P_LATERAL_ATTENUATION] = self.lateral_attenuation
        p[P_C1], p[P_C2], p[P_C3] = srf.c1, srf.c2, srf.c3
        p[P_C4], p[P_C5] = self.c4, self.c5
        p[P_EPS] = self.contact_speed_eps
        p[P_TAIL] = FRICTION_TAILS.index(self.friction_tail)
        s_star = srf.peak_slip
        p[P_PEAK_SLIP] = 1e300 if math.isinf(s_star) else s_star
        p[P_PEAK_FRICTION] = srf.peak_friction
        p[P_GAMMA1], p[P_GAMMA2] = self.energy_weight
        p[P_LOAD_SPLIT] = self.wheel_load_split
        return p


def with_friction_and_mass(
    p: np.ndarray, friction: float, mass: float, load_follows_mass: bool
) -> np.ndarray:
    """The packed parameters ``p`` with mu(s) scaled by ``friction`` (c1 and c3) and the mass by ``mass``.

    The same array as packing the model with ``Surface(c1 friction, c2, c3 friction)`` and the
    mass times ``mass`` (the peak slip does not change; the peak friction scales), without building
    one; F_Z follows the mass when ``load_follows_mass`` (``wheel_load`` None: F_Z = m g / 2).
    """
    q = p.copy()
    q[P_C1] *= friction
    q[P_C3] *= friction
    q[P_PEAK_FRICTION] *= friction
    q[P_MASS] *= mass
    if load_follows_mass:
        q[P_WHEEL_LOAD] *= mass
    return q
