"""The MuJoCo plant's settings (config keys ``truth.mujoco.<field>``), their defaults and bounds.

The defaults and why they were chosen are in docs/tracking.md ("A second physics: MuJoCo").
"""

from __future__ import annotations

from dataclasses import dataclass

from slipplan.validation import Interval, InvalidValue, check, check_fields, require

#: MuJoCo's friction cones (``opt.cone``).
CONES = ("elliptic", "pyramidal")

#: The bounds of the numeric settings (key ``truth.mujoco.<field>``).
BOUNDS = {
    "timestep": Interval(1e-5, 1e-2),  # s
    "impratio": Interval(1.0, 1e3),
    "caster_load": Interval(0.0, 0.5),  # share of the weight on the caster
}
FRICTION = Interval(0.0, 10.0, lo_open=True)
SOLREF = (Interval(1e-4, 1.0), Interval(0.1, 10.0))  # time constant [s], damping ratio
SOLIMP = (Interval(0.0, 1.0, lo_open=True, hi_open=True),) * 2 + (Interval(0.0, 1.0, lo_open=True),)


@dataclass(frozen=True)
class MujocoOptions:
    """How the robot and its contacts are simulated in MuJoCo.

    friction : the sliding friction coefficient mu of wheel and floor (None: the true surface's
        Burckhardt peak, :attr:`slipplan.model.surfaces.Surface.peak_friction`).
    timestep : MuJoCo's time step [s] (``opt.timestep``); it must divide the sample period.
    cone : the friction cone, one of :data:`CONES` (``opt.cone``).
    impratio : the ratio of frictional to normal constraint impedance (``opt.impratio``).
    solref : (time constant [s], damping ratio) of the contacts (``geom solref``); the time
        constant at least twice the time step.
    solimp : (d0, d_width, width [m]) of the contacts' impedance (``geom solimp``).
    caster_load : the share of the robot's weight on the frictionless rear caster (the centre of
        mass lies that share of the caster's distance behind the axle).
    """

    friction: float | None = None
    timestep: float = 1e-3
    cone: str = "elliptic"
    impratio: float = 10.0
    solref: tuple[float, float] = (0.005, 1.0)
    solimp: tuple[float, float, float] = (0.99, 0.999, 0.001)
    caster_load: float = 0.0

    def __post_init__(self) -> None:
        if self.cone not in CONES:
            raise InvalidValue(f"truth.mujoco.cone: must be one of {CONES}, got {self.cone!r}")
        check_fields("truth.mujoco", self, BOUNDS)
        if self.friction is not None:
            check("truth.mujoco.friction", self.friction, FRICTION)
        for key, limits in (("solref", SOLREF), ("solimp", SOLIMP)):
            values = list(getattr(self, key))
            require(len(values) == len(limits), f"truth.mujoco.{key}", f"needs {len(limits)} entries")
            for i, (v, interval) in enumerate(zip(values, limits, strict=True)):
                check(f"truth.mujoco.{key}[{i}]", v, interval)
        require(
            self.solref[0] >= 2.0 * self.timestep,
            "truth.mujoco.solref",
            f"the time constant must be at least twice truth.mujoco.timestep, got {self.solref[0]:g}",
        )
