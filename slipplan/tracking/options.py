"""How a closed loop is sampled and measured (config keys ``tracking.<field>``)."""

from __future__ import annotations

from dataclasses import dataclass

from slipplan.validation import InvalidValue, check

#: How the plan's torque is brought to a sample interval [t_k, t_k + Ts):
#: "left" u(t_k); "mean" the interval's mean of u(t) (the same impulse);
#: "corrected" the mean, then Gauss-Newton on the held torques until the nominal sampled
#: trajectory meets the target within the plan's tolerance.
HOLDS = ("left", "mean", "corrected")


@dataclass(frozen=True)
class TrackingOptions:
    """The sampled loop: period, reference hold, measurement noise and delay, torque limit.

    sample_period : Ts [s]; it must divide the plan's horizon T.
    hold : one of :data:`HOLDS`, the reference torques every controller starts from.
    position_noise, heading_noise : sigma [m] and [rad] of the Gaussian noise added to the
        measured x, y and theta (0: exact measurement); the velocities are measured exactly.
    seed : the noise generator's seed (numpy's default_rng).
    delay_samples : the measurement reaches the controller this many samples late (0 or 1).
    torque_limit : |u_i| <= this [N m] besides the nominal robot's own ``robot.torque_limit``
        (None, the default: that one alone); the smaller of the two is in force, and a clipped
        sample counts as saturated.
    pose_filter : whether the controllers see the pose filtered on the exact rates
        (:mod:`slipplan.tracking.estimator`) rather than as measured; with no noise they are one.
    dead_reckoning_sigma : sigma_p [m] per sample of the filter's prediction from the rates.
    slip_guard : the longitudinal slip ratio past which (and past the reference's own) no correction
        adds torque to a wheel in the direction of its slip (:mod:`slipplan.tracking.traction`);
        None: no guard.  The default lies past the peak slip of every Table 2 surface.
    trials : how many trials a controller that learns across trials (``learning``) drives; trial
        j+1 drives a plan re-made on the model identified over trial j
        (:mod:`slipplan.tracking.trials`).  Other controllers drive one.
    """

    sample_period: float = 0.05
    hold: str = "corrected"
    position_noise: float = 0.0
    heading_noise: float = 0.0
    seed: int = 0
    delay_samples: int = 0
    torque_limit: float | None = None
    trials: int = 1
    pose_filter: bool = True
    dead_reckoning_sigma: float = 1e-3
    slip_guard: float | None = 0.5

    def __post_init__(self) -> None:
        if self.hold not in HOLDS:
            raise InvalidValue(f"tracking.hold: must be one of {HOLDS}, got {self.hold!r}")
        for key in ("sample_period", "position_noise", "heading_noise", "seed", "delay_samples", "trials"):
            check(f"tracking.{key}", getattr(self, key))
        if not isinstance(self.pose_filter, bool):
            raise InvalidValue(f"tracking.pose_filter: must be true or false, got {self.pose_filter!r}")
        check("tracking.dead_reckoning_sigma", self.dead_reckoning_sigma)
        for key in ("torque_limit", "slip_guard"):
            if getattr(self, key) is not None:
                check(f"tracking.{key}", getattr(self, key))

    @property
    def noisy(self) -> bool:
        return self.position_noise > 0 or self.heading_noise > 0
