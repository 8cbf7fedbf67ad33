"""The pose the controllers see: a Kalman filter of the noisy pose on the exactly measured rates.

The loop measures x, y and l theta with Gaussian noise (sigma_m: ``tracking.position_noise``, and
l ``tracking.heading_noise``) and the rates (x_dot, y_dot, l theta_dot) exactly.  Each pose
coordinate p is predicted from the last estimate by the trapezoid of the measured rates,

    p_k^- = p_k-1 + Ts (v_k-1 + v_k) / 2,

whose error, a random walk of ``tracking.dead_reckoning_sigma`` sigma_p per sample, is corrected by
the measurement with the steady-state Kalman gain of that model (:func:`kalman_gain`),

    p_k = p_k^- + kappa (z_k - p_k^-).

A noise-free measurement (sigma_m = 0) gives kappa = 1: the estimate is the measurement itself,
bit for bit, so a noise-free loop is the same with the filter or without it.
"""

from __future__ import annotations

import math

import numpy as np

POSE, RATES = slice(0, 3), slice(5, 8)  # x, y, l theta and their rates in x = (w, w_dot)


def kalman_gain(measurement_sigma: float, process_sigma: float) -> float:
    """The steady-state gain of the scalar Kalman filter of a random walk (variance q = sigma_p^2 per
    sample) measured with variance r = sigma_m^2: the prior variance solves P^2 = q P + q r, so
    P = (q + sqrt(q^2 + 4 q r)) / 2 and kappa = P / (P + r); 1 where r = 0."""
    q, r = process_sigma**2, measurement_sigma**2
    if r == 0.0:
        return 1.0
    prior = 0.5 * (q + math.sqrt(q * q + 4.0 * q * r))
    return prior / (prior + r)


class PoseFilter:
    """The estimate of x from each new measurement (module docstring); the measurements must come in
    sample order, one per sample."""

    def __init__(self, sample_period: float, gains: np.ndarray) -> None:
        self.sample_period = sample_period
        self.gains = np.asarray(gains, dtype=float)  # kappa of x, y and l theta
        self.passes = bool(np.all(self.gains == 1.0))  # kappa = 1: the measurement itself
        self.last: np.ndarray | None = None

    def update(self, measured: np.ndarray) -> np.ndarray:
        estimate = np.array(measured, dtype=float)
        if self.last is not None and not self.passes:
            prior = self.last[POSE] + 0.5 * self.sample_period * (self.last[RATES] + measured[RATES])
            estimate[POSE] = prior + self.gains * (measured[POSE] - prior)
        self.last = estimate
        return estimate


def pose_filter(options, half_axle: float, controller) -> PoseFilter:
    """The loop's filter for ``options`` (:class:`~slipplan.tracking.options.TrackingOptions`): the
    gains of its pose noise and dead-reckoning sigma, or 1 (no filtering) with ``pose_filter`` off or
    for a controller that filters the pose on its own model (``filters_pose``: ``learning``)."""
    on = options.pose_filter and not getattr(controller, "filters_pose", False)
    sigmas = (options.position_noise, options.position_noise, half_axle * options.heading_noise)
    gains = [kalman_gain(s, options.dead_reckoning_sigma) if on else 1.0 for s in sigmas]
    return PoseFilter(options.sample_period, np.array(gains))
