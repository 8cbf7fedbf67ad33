"""Physical properties of the slip model (Table 1, Eqs. 2-10)."""

import numpy as np
import pytest

from slipplan.model.dynamics import slip_forces_and_jacobian, wheel_slips
from slipplan.model.params import SlipModel
from slipplan.model.slip import friction_over_slip, wheel_force, wheel_slip
from tests.conftest import random_states

N_STATES = 10_000


@pytest.mark.parametrize("tail", ["saturate", "zero"])
def test_slip_forces_never_do_positive_work(surface_model, tail):
    model = SlipModel(surface=surface_model.surface, friction_tail=tail)
    p = model.pack()
    xs = random_states(np.random.default_rng(1), N_STATES, model.robot.half_axle)
    powers = np.empty(N_STATES)
    scale = np.empty(N_STATES)
    for j, x in enumerate(xs):
        fs, _, _ = slip_forces_and_jacobian(x, p)
        powers[j] = fs @ x[5:]
        scale[j] = np.abs(fs) @ np.abs(x[5:])
    assert np.all(np.isfinite(powers))
    assert np.all(powers <= 1e-12 * scale), f"max positive power {powers.max():.3e}"


def test_slip_forces_strictly_dissipate_when_wheels_slip(surface_model):
    p = surface_model.pack()
    xs = random_states(np.random.default_rng(2), 2000, surface_model.robot.half_axle)
    xs = xs[np.abs(xs[:, 5:]).min(axis=1) > 1e-3]  # clearly moving, clearly slipping
    for x in xs:
        fs, _, _ = slip_forces_and_jacobian(x, p)
        assert fs @ x[5:] < 0


def test_no_slip_no_force(surface_model):
    """Pure rolling, A(w) w_dot = 0, gives Fs = 0."""
    p = surface_model.pack()
    l = surface_model.robot.half_axle
    rng = np.random.default_rng(3)
    for _ in range(100):
        th, v, om = rng.uniform(-np.pi, np.pi), rng.normal(), rng.normal()
        x = np.zeros(10)
        x[2] = l * th
        x[5], x[6], x[7] = v * np.cos(th), v * np.sin(th), om
        x[8], x[9] = v + om, v - om
        fs, _, _ = slip_forces_and_jacobian(x, p)
        assert np.max(np.abs(fs)) < 1e-9


@pytest.mark.parametrize("a_lat", [0.0, 0.05, -0.3])
@pytest.mark.parametrize("u_f", [1.0, 0.01, -0.5])
def test_slips_and_forces_are_continuous_across_the_switch(surface_model, a_lat, u_f):
    """At v_R cos(alpha) = v_W both branches of Table 1 give s_L = 0, s_S = tan(alpha)."""
    p = surface_model.pack()
    v_w2 = u_f**2 + a_lat**2 + p[12] ** 2
    v_switch = v_w2 / u_f
    sides = []
    for delta in (-1e-12, 1e-12):
        v_roll = v_switch * (1 + delta)
        a_long = u_f - v_roll
        s_l, s_s, _, driving = wheel_slip(a_long, a_lat, v_roll, p)
        f_f, f_r, _, _ = wheel_force(a_long, a_lat, v_roll, 0.0, p)
        sides.append((driving, s_l, s_s, f_f, f_r))
    (d0, *below), (d1, *above) = sides
    if u_f > 0:
        assert (d0, d1) == (False, True)
        assert below[0] == pytest.approx(0.0, abs=1e-8)
        assert below[1] == pytest.approx(a_lat / u_f, rel=1e-6, abs=1e-12)  # tan(alpha)
    np.testing.assert_allclose(below, above, rtol=1e-6, atol=1e-8)


def test_braking_and_driving_follow_table1():
    p = SlipModel().pack()
    # wheel rolls slower than the ground passes: braking, s_L = (v_R cos a - v_W) / v_W < 0
    s_l, _, _, driving = wheel_slip(0.5, 0.0, 0.5, p)  # u_f = 1.0, v_R = 0.5
    assert not driving and s_l == pytest.approx(-0.5)
    # wheel spins faster: driving, s_L = (v_R cos a - v_W) / (v_R cos a) in (0, 1)
    s_l, s_s, _, driving = wheel_slip(-1.0, 0.1, 2.0, p)  # u_f = 1.0
    v_w = np.hypot(1.0, 0.1)
    cos_a = 1.0 / v_w
    assert driving and s_l == pytest.approx((2.0 * cos_a - v_w) / (2.0 * cos_a))
    assert s_s == pytest.approx(0.1)  # tan(alpha)


def test_spinning_wheel_pushes_a_standing_robot():
    """At v_W = 0 the force opposes the slip velocity (READING.md), not zero."""
    p = SlipModel().pack()
    f_f, f_r, _, _ = wheel_force(-1.0, 0.0, 1.0, 0.0, p)  # robot at rest, wheel spinning forward
    assert f_f > 0.5 * SlipModel().normal_force and abs(f_r) < 1e-12


@pytest.mark.parametrize("tail", ["saturate", "zero"])
def test_friction_coefficient_is_never_negative(surface_model, tail):
    p = SlipModel(surface=surface_model.surface, friction_tail=tail).pack()
    for s in np.concatenate([np.linspace(0, 5, 501), np.logspace(0, 8, 50)]):
        h, dh, _ = friction_over_slip(s, 0.0, p)
        assert h * s >= 0.0
    h0, _, _ = friction_over_slip(0.0, 0.0, p)
    c1, c2, c3 = surface_model.surface.c1, surface_model.surface.c2, surface_model.surface.c3
    assert h0 == pytest.approx(c1 * c2 - c3)  # slope of Eq. 4 at s = 0


def test_friction_derivative_matches_finite_differences(surface_model):
    p = SlipModel(surface=surface_model.surface, c4=0.03).pack()
    for s in (1e-7, 1e-3, 0.05, 0.3, 2.0):
        for v in (0.0, 1.3):
            h, dh, dv = friction_over_slip(s, v, p)
            e = 1e-6 * max(s, 1e-2)
            fd = (friction_over_slip(s + e, v, p)[0] - friction_over_slip(s - e, v, p)[0]) / (2 * e)
            fv = (friction_over_slip(s, v + 1e-6, p)[0] - friction_over_slip(s, v - 1e-6, p)[0]) / 2e-6
            assert dh == pytest.approx(fd, rel=1e-5, abs=1e-6)
            assert dv == pytest.approx(fv, rel=1e-5, abs=1e-8)


def test_less_friction_more_slip():
    """The same torques give larger slip on snow and ice than on dry asphalt."""
    from slipplan.model.surfaces import SURFACES
    from slipplan.simulation.simulate import simulate
    from tests.conftest import paper_problem

    fig3, _ = paper_problem("fig3")
    peak = {}
    for name in ("asphalt_dry", "snow", "ice"):
        res = simulate(SlipModel(surface=SURFACES[name]), fig3.basis, fig3.lambda0, fig3.x0, n_output=201)
        after_start = res.t > 0.5  # the start-up transient from rest has s_L ~ 1 on every surface
        peak[name] = np.median(np.abs(res.s_long[after_start]))
    assert peak["snow"] > 2 * peak["asphalt_dry"]
    assert peak["ice"] > peak["snow"]


def test_slips_at_rest_are_finite():
    p = SlipModel().pack()
    s_l, s_s, s_res, _ = wheel_slips(np.zeros(10), p)
    assert np.all(np.isfinite(np.concatenate([s_l, s_s, s_res])))


def test_slips_follow_table1_written_with_the_slip_angle(surface_model):
    """Independent check of the unified formula: Table 1 branch by branch, with alpha from Sect. 4's atan2."""
    from tests.reference import contact_point_velocities, lateral_slip_angles

    p = surface_model.pack()
    xs = random_states(np.random.default_rng(11), 3000, surface_model.robot.half_axle)
    checked = 0
    for x in xs:
        v_w = np.hypot(*contact_point_velocities(x, p).T)
        if v_w.min() < 1e-3:  # away from the regularised region v_W ~ eps
            continue
        alpha = lateral_slip_angles(x, p)
        s_long, s_lat, _, driving = wheel_slips(x, p)
        for i in range(2):
            v_r = x[8 + i]
            if v_r * np.cos(alpha[i]) <= v_w[i]:  # braking
                want = ((v_r * np.cos(alpha[i]) - v_w[i]) / v_w[i], v_r * np.sin(alpha[i]) / v_w[i], False)
            else:  # driving
                want = ((v_r * np.cos(alpha[i]) - v_w[i]) / (v_r * np.cos(alpha[i])), np.tan(alpha[i]), True)
            assert driving[i] == want[2]
            np.testing.assert_allclose([s_long[i], s_lat[i]], want[:2], rtol=1e-7, atol=1e-9)
            checked += 1
    assert checked > 2000
