"""The plant of a closed loop: what gives the state after one held-torque interval.

A plant is started at the plan's x0 (:meth:`start`) and then asked, once per sample interval, for
the state at its end under the torque held over it (:meth:`step`, a
:class:`~slipplan.simulation.sampled.HeldStep` with Table 3's four integrals over the interval).
Its ``model`` is the slipplan model of the same robot and surface: the closed loop reads the half
axle l from it (the output y = (x, y, w3 / l)).  Two physics implement it (``truth.plant``):

- ``slipplan``: the true model (:func:`slipplan.tracking.truth.true_model`) integrated by
  :func:`~slipplan.simulation.sampled.held_step` with the reference's integrator options;
- ``mujoco``: the robot in MuJoCo (:mod:`slipplan.tracking.mujoco`), imported only when chosen.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Protocol

import numpy as np

from slipplan.model.params import SlipModel
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.sampled import HeldStep, held_step
from slipplan.simulation.simulate import checked_state
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.truth import Mismatch
from slipplan.validation import InvalidValue

#: The physics a closed loop can be driven on (config key ``truth.plant``).
PLANTS = ("slipplan", "mujoco")


class Plant(Protocol):
    """What a closed loop drives (module docstring)."""

    model: SlipModel

    def start(self, x0: np.ndarray) -> None: ...

    def step(self, u: np.ndarray, duration: float) -> HeldStep: ...


@dataclass(frozen=True)
class PlantChoice:
    """Which physics drives a closed loop (``truth.plant``) and, for MuJoCo, its settings."""

    name: str = "slipplan"
    mujoco: MujocoOptions = field(default_factory=MujocoOptions)

    def __post_init__(self) -> None:
        if self.name not in PLANTS:
            raise InvalidValue(f"truth.plant: must be one of {PLANTS}, got {self.name!r}")

    def check(self, mismatch: Mismatch) -> None:
        """:class:`InvalidValue` for a ``truth`` key that MuJoCo's robot has no counterpart of."""
        for key in ("lateral_attenuation", "wheel_load_split", "contact_speed_eps"):
            if self.name == "mujoco" and getattr(mismatch, key) is not None:
                raise InvalidValue(f"truth.{key}: slipplan's model only; MuJoCo's contact has no such value")

    def label(self, mismatch: Mismatch) -> str:
        """The cell's name: the mismatch's label (:meth:`Mismatch.label`), after ``mujoco`` (and its
        explicit friction, ``mu <value>``) on the MuJoCo plant."""
        if self.name == "slipplan":
            return mismatch.label()
        parts = ["mujoco"] + ([f"mu {self.mujoco.friction:g}"] if self.mujoco.friction is not None else [])
        return ", ".join(parts + ([] if mismatch.is_nominal else [mismatch.label()]))


class ModelPlant:
    """slipplan's own switched model as the plant: one :func:`held_step` per interval."""

    def __init__(self, model: SlipModel, options: IntegratorOptions = IntegratorOptions()):
        self.model, self.options = model, options
        self._p = model.pack()
        self._x = None

    def start(self, x0: np.ndarray) -> None:
        self._x = checked_state(x0)

    def step(self, u: np.ndarray, duration: float) -> HeldStep:
        step = held_step(self.model, u, self._x, duration, options=self.options, p=self._p)
        if step.success:
            self._x = step.x
        return step


def as_plant(plant: SlipModel | Plant, options: IntegratorOptions) -> Plant:
    """``plant`` itself, or a :class:`SlipModel` as its :class:`ModelPlant` with ``options``."""
    return ModelPlant(plant, options) if isinstance(plant, SlipModel) else plant


def make_plant(choice: PlantChoice, model: SlipModel, options: IntegratorOptions) -> Plant:
    """The plant ``choice`` names, of the true model ``model`` (MuJoCo: its robot and surface)."""
    if choice.name == "mujoco":
        from slipplan.tracking.mujoco.plant import MujocoPlant

        try:
            return MujocoPlant(model, choice.mujoco)
        except ImportError as err:  # the one dependency only this plant needs
            message = f"mujoco cannot be imported ({err}); install requirements.lock"
            raise InvalidValue(f"truth.plant: {message}") from None
    return ModelPlant(model, options)
