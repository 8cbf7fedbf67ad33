"""Independent references for the model's formulas, written from the paper's equations in numpy.

The package computes these quantities inside its compiled kernels in another form; the tests
compare the two.
"""

import math

import numpy as np

from slipplan.model.dynamics import N_STATE, acceleration_and_jacobian
from slipplan.model.params import P_HALF_AXLE, P_RADIUS, P_WHEEL_INERTIA


def state_derivative(x, u, p):
    """x_dot = f(x) + g(x) u (Eq. 11): (w_dot, w_ddot)."""
    acc, _, _ = acceleration_and_jacobian(x, np.asarray(u, dtype=float), p)
    return np.concatenate([x[5:], acc])


def pfaffian(x, p):
    """The 3x5 Pfaffian matrix A(w) of Eq. 48: the lateral row, then the longitudinal rows of wheels 1, 2."""
    th = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(th), math.sin(th)
    return np.array([[s, -c, 0, 0, 0], [c, s, 1.0, -1.0, 0], [c, s, -1.0, 0, -1.0]])


def control_matrix(p):
    """g(x) = (0, P^-1 B), a constant 10x2 matrix (Eq. 11): torque u_i acts on r phi_i with gain r / I_w."""
    g = np.zeros((N_STATE, 2))
    g[8, 0] = g[9, 1] = p[P_RADIUS] / p[P_WHEEL_INERTIA]
    return g


def contact_point_velocities(x, p):
    """(x_dot_i, y_dot_i) of the wheels' contact points, shape (2, 2) (Sect. 4).

    (x1, y1) = (w1 + l sin th, w2 - l cos th) is wheel 1 (right), (x2, y2) = (w1 - l sin th, w2 + l cos th).
    """
    th = x[2] / p[P_HALF_AXLE]
    c, s = math.cos(th), math.sin(th)
    return np.array([[x[5] + c * x[7], x[6] + s * x[7]], [x[5] - c * x[7], x[6] - s * x[7]]])


def lateral_slip_angles(x, p):
    """alpha_i = w3/l - atan2(y_dot_i, x_dot_i), wrapped to (-pi, pi] (Sect. 4)."""
    v = contact_point_velocities(x, p)
    alpha = x[2] / p[P_HALF_AXLE] - np.arctan2(v[:, 1], v[:, 0])
    return np.angle(np.exp(1j * alpha))


def design_matrix(basis, t):
    """Ps(t), shape (len(t), m, s): u(t_j) = Ps(t_j) @ lambda (Eq. 12), from sin and cos directly."""
    t = np.atleast_1d(np.asarray(t, dtype=float))
    k = np.arange(1, basis.order + 1)
    row = np.empty((t.size, basis.n_per_input))
    row[:, 0] = 1.0
    row[:, 1::2] = np.sin(basis.omega * np.outer(t, k))
    row[:, 2::2] = np.cos(basis.omega * np.outer(t, k))
    ps = np.zeros((t.size, basis.n_inputs, basis.n_params))
    for i in range(basis.n_inputs):
        ps[:, i, i * basis.n_per_input : (i + 1) * basis.n_per_input] = row
    return ps
