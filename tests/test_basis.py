import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from scipy.integrate import quad

from slipplan.model.basis import FourierBasis
from tests.reference import design_matrix


@pytest.mark.parametrize("order", [0, 1, 2, 3, 5])
def test_fourier_basis_has_two_blocks_of_2p_plus_1_columns(order):
    basis = FourierBasis(order, 4.0)
    assert basis.n_params == 2 * (2 * order + 1)
    ps = design_matrix(basis, np.linspace(0, 4, 7))
    assert ps.shape == (7, 2, basis.n_params)
    assert np.all(ps[:, 0, basis.n_per_input :] == 0) and np.all(ps[:, 1, : basis.n_per_input] == 0)


@pytest.mark.parametrize("order", [1, 3])
def test_fourier_basis_is_orthogonal_on_the_horizon(order):
    basis = FourierBasis(order, 2.5)
    b = basis.n_per_input
    gram = np.empty((b, b))
    for i in range(b):
        for j in range(b):
            gram[i, j] = quad(
                lambda t, i=i, j=j: basis.rows([t])[0, i] * basis.rows([t])[0, j], 0, 2.5, limit=200
            )[0]
    np.testing.assert_allclose(gram, basis.gram()[:b, :b], atol=1e-10)


@given(st.integers(0, 20), st.floats(0.01, 1000.0), st.floats(0.0, 1.0))
def test_the_fourier_row_recurrence_equals_sin_and_cos_of_k_omega_t_to_1e_13(order, horizon, fraction):
    """The angle-addition recurrence of fourier_row against numpy's sin and cos, on all of [0, T]."""
    basis = FourierBasis(order, horizon)
    t = fraction * horizon
    k = np.arange(1, order + 1) * basis.omega * t
    expected = np.concatenate(([1.0], np.column_stack((np.sin(k), np.cos(k))).ravel()))
    np.testing.assert_allclose(basis.rows([t])[0], expected, rtol=0, atol=1e-13)


def test_controls_are_ps_times_lambda():
    basis = FourierBasis(2, 4.0)
    lam = np.arange(10.0)
    t = np.linspace(0, 4, 5)
    np.testing.assert_allclose(basis.controls(t, lam), design_matrix(basis, t) @ lam, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("bad", [-1, 1.5])
def test_fourier_order_must_be_a_non_negative_integer(bad):
    with pytest.raises(ValueError, match="order"):
        FourierBasis(bad, 4.0)
