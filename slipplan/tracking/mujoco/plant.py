"""The Pioneer 2DX driven in MuJoCo: the plant of ``truth.plant=mujoco`` (docs/tracking.md).

The MJCF model is :func:`~slipplan.tracking.mujoco.mjcf.pioneer_mjcf` of the true robot, on a floor
of sliding friction mu (``truth.mujoco.friction``, or the true surface's Burckhardt peak).  Each
held interval is ``duration / timestep`` calls of ``mj_step`` with the motors' torques fixed; the
state is read back through :func:`~slipplan.tracking.mujoco.state.to_x`.  Table 3's four integrals
are sums over MuJoCo's steps (1/2 u^T Gamma u, |A(w) w_dot|^2 of Eq. 48 on the mapped state, v^T v
and the squared finite-difference acceleration).  A step that MuJoCo flags (a warning, e.g. an
unstable acceleration that makes it reset the state), a non-finite state, or a chassis tilted past
``TOPPLED_TILT`` fails the interval: the loop ends with ``plant_failure`` and the message.
This is the only module that imports ``mujoco``, on first use.
"""

from __future__ import annotations

import math

import numpy as np

from slipplan.model.dynamics import constraint_velocities
from slipplan.model.params import P_GAMMA1, P_GAMMA2, SlipModel
from slipplan.simulation.augmented import INTEGRAL_NAMES
from slipplan.simulation.integrators.base import SimulationStatus
from slipplan.simulation.sampled import HeldStep
from slipplan.simulation.simulate import checked_state
from slipplan.tracking.mujoco.mjcf import pioneer_mjcf
from slipplan.tracking.mujoco.options import MujocoOptions
from slipplan.tracking.mujoco.state import from_x, rotation, to_x
from slipplan.validation import InvalidValue

TOPPLED_TILT = math.radians(45.0)  # the chassis' tilt from the vertical beyond which the robot has toppled
SETTLE_S = 0.5  # s at rest that give the height and pitch on which a state is set


class MujocoPlant:
    """The true robot and surface of ``model`` in MuJoCo with ``options``."""

    def __init__(self, model: SlipModel, options: MujocoOptions = MujocoOptions()):
        import mujoco

        self._mj = mujoco
        self.model, self.options = model, options
        self.friction = model.surface.peak_friction if options.friction is None else options.friction
        self.xml = pioneer_mjcf(model.robot, self.friction, options)
        self._m = mujoco.MjModel.from_xml_string(self.xml)
        self._d = mujoco.MjData(self._m)
        self._p = model.pack()
        self._l, self._r = model.robot.half_axle, model.robot.wheel_radius
        self.rest = self._settled()
        self._theta = 0.0
        self.largest_lift = 0.0  # m: the chassis' largest rise above its rest height since start()

    def _settled(self) -> np.ndarray:
        """qpos of the robot at rest at heading 0 after ``SETTLE_S`` (its contact height and pitch)."""
        d = self._d
        self._mj.mj_resetData(self._m, d)
        self._mj.mj_step(self._m, d, nstep=round(SETTLE_S / self.options.timestep))
        rest = d.qpos.copy()
        rest[3:7] /= np.linalg.norm(rest[3:7])
        return rest

    def start(self, x0: np.ndarray) -> None:
        """Set the robot to slipplan's state ``x0`` (:func:`~slipplan.tracking.mujoco.state.from_x`)."""
        x0 = checked_state(x0)
        mj, d = self._mj, self._d
        mj.mj_resetData(self._m, d)
        d.qpos[:], d.qvel[:] = from_x(x0, self._l, self._r, self.rest)
        mj.mj_forward(self._m, d)
        self._theta = x0[2] / self._l
        self.largest_lift = 0.0

    def state(self) -> np.ndarray:
        """slipplan's x of MuJoCo's current state (the heading unwound next to the last one)."""
        x = to_x(self._d.qpos, self._d.qvel, self._l, self._r, self._theta)
        self._theta = x[2] / self._l
        return x

    def steps(self, duration: float) -> int:
        """How many MuJoCo steps make ``duration``, or :class:`InvalidValue` if it is not a multiple."""
        n = round(duration / self.options.timestep)
        if n < 1 or abs(n * self.options.timestep - duration) > 1e-9 * duration:
            raise InvalidValue(
                f"truth.mujoco.timestep: must divide the sample period {duration:g} s, "
                f"got {self.options.timestep:g}"
            )
        return n

    def step(self, u: np.ndarray, duration: float) -> HeldStep:
        """The state after ``duration`` under the held torques ``u``, with the interval's integrals."""
        u = np.asarray(u, dtype=float)
        if u.shape != (2,) or not np.all(np.isfinite(u)):
            raise InvalidValue(f"u: must be 2 finite torques, got {u.tolist()}")
        mj, m, d, dt = self._mj, self._m, self._d, self.options.timestep
        d.ctrl[:] = u
        warnings = [w.number for w in d.warning]
        totals = np.zeros(len(INTEGRAL_NAMES))
        energy = 0.5 * (self._p[P_GAMMA1] * u[0] ** 2 + self._p[P_GAMMA2] * u[1] ** 2)
        said: list[str] = []  # MuJoCo's warnings, kept from its console and its MUJOCO_LOG.TXT
        previous = mj.get_mju_user_warning()
        mj.set_mju_user_warning(said.append)
        try:
            x = self.state()
            for _ in range(self.steps(duration)):
                mj.mj_step(m, d)
                self.largest_lift = max(self.largest_lift, d.qpos[2] - self.rest[2])
                new = self.state()
                slip = sum(v * v for v in constraint_velocities(new, self._p))
                accel = (new[5:7] - x[5:7]) / dt
                totals += dt * np.array([energy, slip, new[5] ** 2 + new[6] ** 2, accel @ accel])
                x = new
        finally:
            mj.set_mju_user_warning(previous)
        integrals = {k: float(v) for k, v in zip(INTEGRAL_NAMES, totals, strict=True)}
        failure = self._failure(warnings, said)
        status = SimulationStatus.failed if failure else SimulationStatus.success
        return HeldStep(x, None, None, integrals, status, failure)

    def _failure(self, warnings: list[int], said: list[str]) -> str:
        """Why the interval failed ("" if it did not): checked at its end (MuJoCo's warnings are counts)."""
        d = self._d
        for i, before in enumerate(warnings):
            if d.warning[i].number > before:
                text = said[0].strip() if said else "The simulation is unstable."
                return f"MuJoCo's {self._mj.mjtWarning(i).name}: {text}"
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            return f"MuJoCo's state is not finite at its time {d.time:g} s."
        tilt = math.acos(min(1.0, max(-1.0, rotation(d.qpos[3:7])[2, 2])))
        if tilt > TOPPLED_TILT:
            return f"The robot toppled in MuJoCo: the chassis is tilted {math.degrees(tilt):.0f} deg."
        return ""
