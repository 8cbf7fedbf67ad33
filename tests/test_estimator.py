"""The pose filter (slipplan.tracking.estimator): its gain, that it is exact without noise, and what
it does with noise."""

from __future__ import annotations

import numpy as np
import pytest

from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.estimator import kalman_gain, pose_filter
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.truth import Mismatch
from tests.test_tracking import reference, run

NOISE = {"position_noise": 0.01, "heading_noise": 0.5 * np.pi / 180}


@pytest.mark.parametrize(("sigma_m", "sigma_p"), [(0.01, 1e-3), (0.01, 1e-2), (1e-4, 1e-2), (0.05, 1e-4)])
def test_the_steady_state_gain_is_the_fixed_point_of_the_kalman_recursion(sigma_m, sigma_p):
    r, q, posterior = sigma_m**2, sigma_p**2, sigma_m**2
    for _ in range(100_000):  # P- = P + q; kappa = P- / (P- + r); P = (1 - kappa) P-
        prior = posterior + q
        gain = prior / (prior + r)
        posterior = (1.0 - gain) * prior
    assert kalman_gain(sigma_m, sigma_p) == pytest.approx(gain, rel=1e-9)
    assert kalman_gain(0.0, sigma_p) == 1.0


@pytest.mark.parametrize("controller", ["tvlqr", "nmpc", "backstepping"])
def test_without_noise_the_filtered_loop_is_the_unfiltered_one_bit_for_bit(controller):
    mismatch = Mismatch(mass_factor=1.1)
    on, _ = run(controller, mismatch, TrackingOptions())
    off, _ = run(controller, mismatch, TrackingOptions(pose_filter=False))
    assert np.array_equal(on.x, off.x) and np.array_equal(on.u, off.u)
    assert np.array_equal(on.measured, on.x[:-1])


def test_with_pose_noise_the_filtered_pose_is_closer_to_the_truth_than_the_measurement():
    ref = reference()
    module = CONTROLLERS["open_loop"]
    loops = {
        f: closed_loop(
            ref,
            module.Controller(ref, module.Settings()),
            ref.problem.model,
            TrackingOptions(**NOISE, seed=1, pose_filter=f),
        )  # fmt: skip
        for f in (True, False)
    }
    rms = {
        f: np.sqrt(np.mean((loop.measured[:, :3] - loop.x[:-1, :3]) ** 2, axis=0))
        for f, loop in loops.items()
    }
    assert np.all(rms[True][:2] < 0.5 * rms[False][:2])  # x, y: the gain 0.095 of 1 cm against 1 mm
    assert (
        rms[True][2] < 0.75 * rms[False][2]
    )  # l theta: the gain 0.50 of l 0.5 degrees (1.4 mm) against 1 mm
    assert np.all(loops[True].measured[:, 3:] == loops[True].x[:-1, 3:])  # the rest is measured exactly


@pytest.mark.parametrize("seed", [1, 2])
def test_with_pose_noise_tvlqr_on_the_filtered_pose_ends_closer_and_reaches_the_limit_less(seed):
    ref = reference("table3_2b")  # its plan peaks at 2.2 N m: the measured pose's noise fed back saturates
    results = {
        f: run("tvlqr", options=TrackingOptions(**NOISE, seed=seed, pose_filter=f), ref=ref)
        for f in (True, False)
    }
    at_limit = {
        f: np.mean(np.max(np.abs(loop.u), axis=1) >= 0.999 * loop.torque_limit)
        for f, (loop, _) in results.items()
    }
    assert results[True][1] < 0.5 * results[False][1] and results[True][1] < 0.01
    assert at_limit[False] > 0.1 and at_limit[True] == 0.0


def test_the_learning_controller_is_sent_the_pose_as_measured_it_filters_on_its_own_model():
    ref = reference()
    options, half_axle = TrackingOptions(**NOISE), ref.problem.model.robot.half_axle
    learning = CONTROLLERS["learning"].Controller(ref, CONTROLLERS["learning"].Settings())
    assert np.all(pose_filter(options, half_axle, learning).gains == 1.0)
    tvlqr = CONTROLLERS["tvlqr"].Controller(ref, CONTROLLERS["tvlqr"].Settings())
    assert pose_filter(options, half_axle, tvlqr).gains == pytest.approx([0.0951, 0.0951, 0.498], abs=1e-3)
    assert np.all(pose_filter(TrackingOptions(**NOISE, pose_filter=False), half_axle, tvlqr).gains == 1.0)
