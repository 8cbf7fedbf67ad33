"""The simulator: motion symmetries, the variational equation, integrator independence."""

import dataclasses
from types import SimpleNamespace

import numpy as np
import pytest

from slipplan.model.surfaces import SURFACES
from slipplan.simulation.integrators.base import Attempt
from slipplan.simulation.simulate import IntegratorOptions, SimulationStatus, simulate
from slipplan.simulation.switches import _local_states
from tests.conftest import paper_problem

TIGHT = IntegratorOptions(rtol=1e-11, atol=1e-13)


def fig3_setup(surface="asphalt_dry"):
    """(model, basis, lambda0, x0) of Fig. 3's run, on ``surface``."""
    fig3, _ = paper_problem("fig3")
    model = dataclasses.replace(fig3.model, surface=SURFACES[surface])
    return model, fig3.basis, fig3.lambda0, fig3.x0


def test_no_torque_from_rest_no_motion():
    model, basis, _, _ = fig3_setup()
    x0 = np.zeros(10)
    x0[2] = 0.1
    res = simulate(model, basis, np.zeros(basis.n_params), x0, n_output=50)
    assert res.success
    np.testing.assert_array_equal(res.x, np.tile(x0, (res.t.size, 1)))


@pytest.mark.parametrize("surface", ["asphalt_dry", "snow", "ice"])
def test_equal_torques_from_a_straight_start_drive_straight(surface):
    model, basis, _, _ = fig3_setup(surface)
    lam = basis.repeat([0.4, 0.1, -0.05, 0.02, 0.0])
    res = simulate(model, basis, lam, np.zeros(10), n_output=100)
    assert res.success and res.x_final[0] > 0.5
    assert np.max(np.abs(res.x[:, 1])) < 1e-9  # y unchanged
    assert np.max(np.abs(res.x[:, 2])) < 1e-9  # l * theta unchanged


def test_swapping_the_wheel_torques_mirrors_the_path():
    model, basis, _, _ = fig3_setup("asphalt_wet")
    b = basis.n_per_input
    lam = np.concatenate([[0.5, 0.1, 0.0, 0.0, 0.02], [0.2, -0.1, 0.05, 0.0, 0.0]])
    swapped = np.concatenate([lam[b:], lam[:b]])
    a = simulate(model, basis, lam, np.zeros(10), n_output=60, sensitivity=False, options=TIGHT)
    m = simulate(model, basis, swapped, np.zeros(10), n_output=60, sensitivity=False, options=TIGHT)
    assert abs(a.x_final[2]) > 0.05  # it really turns
    mirror = np.array([1, -1, -1, 1, 1, 1, -1, -1, 1, 1], dtype=float)
    expect = a.x * mirror
    expect[:, [3, 4, 8, 9]] = a.x[:, [4, 3, 9, 8]]  # the wheels trade places
    np.testing.assert_allclose(m.x, expect, rtol=1e-6, atol=1e-8)


@pytest.mark.parametrize("surface", ["asphalt_dry", "snow"])
def test_variational_jacobian_matches_finite_differences_of_the_end_state(surface):
    model, basis, lam, x0 = fig3_setup(surface)
    lam = lam + np.random.default_rng(7).normal(scale=0.05, size=lam.size)
    res = simulate(model, basis, lam, x0, options=TIGHT)
    fd = np.empty_like(res.jacobian)
    h = 1e-5
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = h
        plus = simulate(model, basis, lam + e, x0, sensitivity=False, options=TIGHT).x_final
        minus = simulate(model, basis, lam - e, x0, sensitivity=False, options=TIGHT).x_final
        fd[:, j] = (plus - minus) / (2 * h)
    assert np.linalg.norm(res.jacobian - fd) <= 1e-5 * np.linalg.norm(fd)


def test_slip_task_jacobian_matches_finite_differences():
    model, basis, lam, x0 = fig3_setup("asphalt_wet")
    res = simulate(model, basis, lam, x0, options=TIGHT)
    h = 1e-5
    fd = np.empty(lam.size)
    for j in range(lam.size):
        e = np.zeros(lam.size)
        e[j] = h
        up = simulate(model, basis, lam + e, x0, sensitivity=False, options=TIGHT).integrals["slip_int"]
        dn = simulate(model, basis, lam - e, x0, sensitivity=False, options=TIGHT).integrals["slip_int"]
        fd[j] = (up - dn) / (2 * h)
    assert np.linalg.norm(res.slip_jacobian - fd) <= 1e-5 * np.linalg.norm(fd)


@pytest.mark.parametrize("surface", ["asphalt_dry", "cobblestones_wet", "snow"])
def test_terminal_state_does_not_depend_on_the_integrator(surface):
    """Default tolerance vs tenfold tighter vs Radau at rtol 1e-10: agree to 1e-7 (the default's accuracy)."""
    model, basis, lam, x0 = fig3_setup(surface)
    default = simulate(model, basis, lam, x0)
    tighter = simulate(model, basis, lam, x0, options=IntegratorOptions(rtol=1e-9, atol=1e-11))
    radau = simulate(
        model,
        basis,
        lam,
        x0,
        sensitivity=False,
        method="Radau",
        options=IntegratorOptions(rtol=1e-10, atol=1e-12),
    )
    assert default.success and tighter.success and radau.success and radau.method == "Radau"
    scale = np.maximum(1.0, np.abs(radau.x_final))
    assert np.max(np.abs(default.x_final - radau.x_final) / scale) < 1e-7
    assert np.max(np.abs(tighter.x_final - radau.x_final) / scale) < 1e-8
    assert np.linalg.norm(default.jacobian - tighter.jacobian) < 1e-6 * np.linalg.norm(tighter.jacobian)


def test_energy_integral_equals_the_fourier_quadratic_form():
    model, basis, lam, x0 = fig3_setup()
    res = simulate(model, basis, lam, x0)
    assert res.integrals["energy_int"] == pytest.approx(0.5 * lam @ basis.gram() @ lam, rel=1e-7)


def test_motion_integrals_match_quadrature_of_the_trajectory():
    from scipy.integrate import simpson

    from tests.reference import state_derivative

    model, basis, lam, x0 = fig3_setup("snow")
    res = simulate(model, basis, lam, x0, n_output=4001, sensitivity=False)
    v2 = res.x[:, 5] ** 2 + res.x[:, 6] ** 2
    p = model.pack()
    acc = np.array([state_derivative(x, u, p)[5:7] for x, u in zip(res.x, res.u, strict=True)])
    assert res.integrals["motion_int"] == pytest.approx(simpson(v2, x=res.t), rel=1e-6)
    # v_dot has a start-up spike of width ~1e-5 s; a 1 ms grid resolves the integral to 1e-2
    assert res.integrals["smooth_int"] == pytest.approx(simpson((acc**2).sum(1), x=res.t), rel=1e-2)


@pytest.mark.parametrize("surface", ["snow", "asphalt_dry"])
def test_switches_are_recorded_with_time_and_mode(surface):
    """Between two recorded switches of a wheel its mode is the recorded one, at every sample."""
    model, basis, lam, x0 = fig3_setup(surface)
    res = simulate(model, basis, lam, x0, n_output=401)
    assert res.success and res.switches, "the start from near rest switches wheels to driving"
    assert {s.time for s in res.switches} <= set(res.t)
    for wheel in (1, 2):
        mine = [s for s in res.switches if s.wheel == wheel]
        bounds = [s.time for s in mine] + [np.inf]
        for sw, t_next in zip(mine, bounds[1:], strict=True):
            inside = (res.t > sw.time) & (res.t < t_next)
            assert np.all(res.driving[inside, wheel - 1] == (sw.mode == "driving"))
        before = res.t < (mine[0].time if mine else np.inf)
        assert len(set(res.driving[before, wheel - 1])) <= 1


def test_paper_start_with_a_wheel_at_rest_stays_finite():
    """At x0 of Fig. 3 wheel 2 has v_W = 0 exactly: no NaN, no infinity."""
    model, basis, lam, x0 = fig3_setup()
    res = simulate(model, basis, lam, x0, n_output=101)
    assert res.success
    for arr in (res.x, res.s_long, res.s_lat, res.jacobian):
        assert np.all(np.isfinite(arr))


def test_integrator_failure_is_a_status_not_an_exception():
    model, basis, lam, x0 = fig3_setup()
    res = simulate(model, basis, lam, x0, options=IntegratorOptions(max_steps=5, fallback=None))
    assert res.status is SimulationStatus.work_limit and "max_steps" in res.status.value and res.message


@pytest.mark.parametrize("surface", ["snow", "asphalt_dry"])
def test_refined_switch_times_match_event_location(surface):
    """Root-finding between LSODA's samples and solve_ivp's event location at every step agree.

    Both at a tight tolerance, so that the location methods are compared and not the integrations:
    at rtol 1e-8 the last switch of the asphalt case (a slow crossing) is located 2e-6 s off by
    LSODA's integration error alone, and by how much depends on the machine's LAPACK.
    The BDF backend's counterpart is in test_integrators.py."""
    model, basis, lam, x0 = fig3_setup(surface)
    lam = lam + np.array([0.1, 0.05, 0.0, 0.02, 0.0, -0.1, 0.0, 0.05, 0.0, 0.0])  # a turning plan
    lsoda = IntegratorOptions(integrator="LSODA", rtol=1e-11, atol=1e-13)
    refine = simulate(model, basis, lam, x0, n_output=201, sensitivity=False, options=lsoda)
    tight = IntegratorOptions(rtol=1e-11, atol=1e-13)
    events = simulate(model, basis, lam, x0, n_output=201, sensitivity=False, options=tight, method="Radau")
    assert [(s.wheel, s.mode) for s in refine.switches] == [(s.wheel, s.mode) for s in events.switches]
    np.testing.assert_allclose(
        [s.time for s in refine.switches], [s.time for s in events.switches], atol=1e-6
    )


def test_each_brent_iterate_integrates_from_the_latest_state_known_before_it():
    """Switch refinement: each local state starts at the bracket's start or at an earlier iterate."""
    calls = []

    def clock(system, z0, t_out):  # dz/dt = 1: the state is the time
        calls.append((float(t_out[0]), float(t_out[-1])))
        z = np.array([z0, z0 + t_out[-1] - t_out[0]])
        return Attempt(t_out, z, SimulationStatus.success, "")

    state_at = _local_states(
        clock, SimpleNamespace(deadline=np.inf), (1.0, np.array([1.0])), (2.0, np.array([2.0]))
    )
    for t in (1.5, 1.25, 1.75, 1.6, 1.6, 2.0, 1.0):
        np.testing.assert_allclose(state_at(t), [t], rtol=1e-15)
    assert calls == [(1.0, 1.5), (1.0, 1.25), (1.5, 1.75), (1.5, 1.6)]  # 1.6 twice: one call; ends: none
