"""The slip guard (slipplan.tracking.traction): the slip ratio it measures, when it acts, and what it
does to a loop on ground far slipperier than planned."""

from __future__ import annotations

import numpy as np
import pytest

from slipplan.analysis.tracking import loop_metrics
from slipplan.model.params import P_HALF_AXLE, SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.traction import guarded, slip_ratios
from slipplan.tracking.truth import Mismatch, true_model
from tests.test_tracking import reference, run

P = SlipModel().pack()
L = P[P_HALF_AXLE]


def state(rim1: float, rim2: float, speed: float = 1.0, theta: float = 0.7, turn: float = 0.2) -> np.ndarray:
    """Heading theta, forward speed ``speed``, l theta_dot = ``turn``; wheel 1's contact moves at
    speed + turn, wheel 2's at speed - turn (Eq. 48); the rims at rim1, rim2."""
    x = np.zeros(10)
    x[2] = L * theta
    x[5:8] = speed * np.cos(theta), speed * np.sin(theta), turn
    x[8:10] = rim1, rim2
    return x


def test_the_slip_ratio_is_zero_rolling_positive_spinning_minus_one_locked():
    assert slip_ratios(state(1.2, 0.8), P) == pytest.approx([0.0, 0.0], abs=1e-15)
    assert slip_ratios(state(2.4, 1.6), P) == pytest.approx([0.5, 0.5])  # rims twice the ground's speed
    assert slip_ratios(state(0.0, 0.0), P) == pytest.approx([-1.0, -1.0])  # locked wheels sliding on
    spin = state(0.5, -0.5, speed=0.0, turn=0.0)  # the robot at rest, its wheels spinning
    assert slip_ratios(spin, P) == pytest.approx([1.0, -1.0])
    creep = state(0.01, -0.01, speed=0.0, turn=0.0)  # below V_FLOOR (0.05 m/s) the ratio is to it
    assert slip_ratios(creep, P) == pytest.approx([0.2, -0.2])


def test_the_default_guard_lies_past_every_table_2_surfaces_peak_slip():
    finite = [s.peak_slip for s in SURFACES.values() if np.isfinite(s.peak_slip)]  # ice's curve has none
    assert max(finite) == pytest.approx(SURFACES["cobblestones_dry"].peak_slip, abs=0.0)
    assert 0.39 < max(finite) < TrackingOptions().slip_guard


def on_states(wanted, x, x_ref, slip_guard, u_ref=np.array([1.0, 1.0])):
    """:func:`guarded` of the slip ratios of the measured state x and the reference's x_ref."""
    return guarded(np.asarray(wanted), u_ref, slip_ratios(x, P), slip_ratios(x_ref, P), slip_guard)


def test_a_wheel_slipping_past_the_guard_gets_the_reference_torque_only_where_asked_for_more():
    x, x_ref = state(3.6, 0.8), state(1.2, 0.8)  # wheel 1 at s = 2/3, the reference torques 1 N m
    u, which = on_states(np.array([2.5, 2.5]), x, x_ref, 0.5)
    assert u.tolist() == [1.0, 2.5] and which.tolist() == [True, False]
    less = np.array([0.4, 2.5])  # a correction against the slip passes
    assert on_states(less, x, x_ref, 0.5)[0].tolist() == less.tolist()
    assert not on_states(np.array([2.5, 2.5]), x, x_ref, 0.7)[1].any()  # below the guard
    assert not on_states(np.array([2.5, 2.5]), x, x, 0.5)[1].any()  # the plan slips as much
    locked = state(0.0, 0.8)  # wheel 1 locked: more braking torque is held back, less is not
    assert on_states(np.array([-2.0, 1.0]), locked, x_ref, 0.5)[0].tolist() == [1.0, 1.0]
    assert on_states(np.array([2.0, 1.0]), locked, x_ref, 0.5)[0].tolist() == [2.0, 1.0]


@pytest.mark.parametrize("mismatch", [Mismatch(), Mismatch(mass_factor=1.1), Mismatch(surface="asphalt_wet")])
def test_the_guard_changes_no_torque_of_a_loop_whose_wheels_keep_below_it(mismatch):
    on, _ = run("tvlqr", mismatch, TrackingOptions())
    off, _ = run("tvlqr", mismatch, TrackingOptions(slip_guard=None))
    assert not on.guarded.any() and not off.guarded.any()
    assert np.array_equal(on.u, off.u) and np.array_equal(on.x, off.x)


def test_on_ice_the_guard_takes_tvlqr_off_the_torque_limit_and_it_ends_no_farther():
    """Fig. 3's plan (peak 0.75 N m) on ice: tvlqr meets the lagging robot with ever more torque."""
    at_limit = {}
    for guard in (None, 0.5):
        loop, error = run("tvlqr", Mismatch(surface="ice"), TrackingOptions(slip_guard=guard))
        at_limit[guard] = (np.mean(np.max(np.abs(loop.u), axis=1) >= 0.999 * loop.torque_limit), error)
        assert loop.guarded.any() == (guard is not None)
    (off_share, off_error), (on_share, on_error) = at_limit[None], at_limit[0.5]
    assert off_share > 0.7 and on_share < 0.2
    assert on_error <= off_error
    row = loop_metrics(reference(), loop, true_model(SlipModel(), Mismatch(surface="ice")).pack())
    assert row["guarded_share"] == pytest.approx(np.mean(loop.guarded)) and row["guarded_share"] > 0


def test_the_learning_controller_is_not_guarded():
    loop, _ = run("learning", Mismatch(surface="ice"), TrackingOptions())
    assert not loop.guarded.any()
