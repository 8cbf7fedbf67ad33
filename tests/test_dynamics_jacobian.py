"""The exact state Jacobian against central finite differences."""

import dataclasses

import numpy as np
import pytest

from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import state_jacobian
from slipplan.model.params import SlipModel
from slipplan.simulation.augmented import augmented_rhs
from tests.conftest import random_states
from tests.reference import state_derivative


def fd_jacobian(x, u, p, rel=1e-7):
    jac = np.empty((10, 10))
    for k in range(10):
        h = rel * max(1.0, abs(x[k]))
        e = np.zeros(10)
        e[k] = h
        jac[:, k] = (state_derivative(x + e, u, p) - state_derivative(x - e, u, p)) / (2 * h)
    return jac


@pytest.mark.parametrize("tail", ["saturate", "zero"])
def test_state_jacobian_matches_finite_differences(surface_model, tail):
    model = SlipModel(surface=surface_model.surface, friction_tail=tail, c4=0.03)
    p = model.pack()
    u = np.array([0.4, -0.2])
    xs = random_states(np.random.default_rng(5), 200, model.robot.half_axle)
    xs = xs[np.abs(xs[:, 5:]).min(axis=1) > 1e-2]  # away from the rest cone, where |sigma| is not smooth
    checked = 0
    for x in xs:
        exact = state_jacobian(x, u, p)
        fd = fd_jacobian(x, u, p)
        # skip states within a finite-difference step of a kink (switch or s*)
        fd2 = fd_jacobian(x, u, p, rel=3e-8)
        if np.linalg.norm(fd - fd2) > 1e-6 * np.linalg.norm(fd):
            continue
        checked += 1
        assert np.linalg.norm(exact - fd) <= 1e-5 * np.linalg.norm(exact)
    assert checked >= 20


@pytest.mark.parametrize("side", [-1e-3, 1e-3])
def test_state_jacobian_matches_on_both_sides_of_the_switch(surface_model, side):
    p = surface_model.pack()
    l = surface_model.robot.half_axle
    rng = np.random.default_rng(6)
    u = np.array([0.3, 0.3])
    for _ in range(10):
        x = np.zeros(10)
        th = rng.uniform(-np.pi, np.pi)
        x[2] = l * th
        v, lat, om = 1.0 + rng.uniform(), 0.1 * rng.normal(), 0.2 * rng.normal()
        x[5] = v * np.cos(th) + lat * np.sin(th)
        x[6] = v * np.sin(th) - lat * np.cos(th)
        x[7] = om
        for i, sign in ((0, 1.0), (1, -1.0)):
            u_f = v + sign * om
            x[8 + i] = (u_f**2 + lat**2) / u_f * (1 + side)
        exact = state_jacobian(x, u, p)
        fd = fd_jacobian(x, u, p, rel=1e-8)
        assert np.linalg.norm(exact - fd) <= 1e-5 * np.linalg.norm(exact)


def test_no_nan_or_infinity_at_rest(surface_model):
    p = surface_model.pack()
    for x in (np.zeros(10), np.array([0, 0, 0.3, 0, 0, 0, 0, 0, 1.0, -1.0])):
        assert np.all(np.isfinite(state_derivative(x, np.array([1.0, -1.0]), p)))
        assert np.all(np.isfinite(state_jacobian(x, np.array([1.0, -1.0]), p)))


def test_pfaffian_rows_give_the_constraint_velocities(surface_model):
    """A(w) w_dot of Eq. 48 equals the lateral and longitudinal slip velocities the kernels use."""
    from slipplan.model.dynamics import constraint_velocities
    from tests.reference import pfaffian

    p = surface_model.pack()
    for x in random_states(np.random.default_rng(8), 50, surface_model.robot.half_axle):
        np.testing.assert_allclose(
            pfaffian(x, p) @ x[5:], constraint_velocities(x, p), rtol=1e-13, atol=1e-15
        )


def test_control_matrix_is_the_torque_part_of_the_dynamics(surface_model):
    """f(x) + g u - f(x) = g u with g = (0, P^-1 B) constant (Eq. 11)."""
    from tests.reference import control_matrix

    p = surface_model.pack()
    u = np.array([0.7, -0.3])
    for x in random_states(np.random.default_rng(9), 20, surface_model.robot.half_axle):
        diff = state_derivative(x, u, p) - state_derivative(x, np.zeros(2), p)
        np.testing.assert_allclose(diff, control_matrix(p) @ u, rtol=1e-12, atol=1e-12)


def test_the_compiled_kernels_agree_with_each_other_on_an_asymmetric_model():
    """augmented_rhs compiles dynamics and slip into itself; numba's cache keys it by sensitivity.py only.

    A stale cache (a kernel file edited without `make clean-cache`) shows up here as a mismatch.
    """
    model = dataclasses.replace(SlipModel(), wheel_load_split=0.3, c4=0.03, lateral_attenuation=0.93)
    p = model.pack()
    x = np.array([0.1, -0.2, 0.1, 0.0, 0.0, 0.5, 0.1, 0.05, 0.7, 0.4])
    lam = np.array([0.3, -0.1, 0.05, 0.2, 0.1, -0.05])  # order 1, two inputs
    z = np.concatenate([x, np.zeros(4)])
    basis = FourierBasis(1, 2.0)
    u = basis.controls(np.array([0.3]), lam)[0]
    rhs = augmented_rhs(0.3, z, p, lam, 1, basis.omega, 0)[:10]
    np.testing.assert_allclose(rhs, state_derivative(x, u, p), rtol=1e-12, atol=1e-12)
