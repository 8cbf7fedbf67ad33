"""A variable-order BDF (orders 1-5) whose whole integration loop is compiled (numba).

The step, order and interpolation logic follow scipy's ``BDF``
(scipy/integrate/_ivp/bdf.py: quasi-constant step, difference array, whose operations are in
:mod:`~slipplan.simulation.integrators.bdf_differences`) with its kappas set to 0 (the plain BDF
formulas; scipy's NDF kappas put J(T) 2e-6 off, see docs/integrators.md).  The corrector follows
LSODE's: a simultaneous Newton iteration on the whole augmented system
(:mod:`slipplan.simulation.augmented`) with the matrix diag(I - cA, ..., I - cA, I),
one 10 x 10 matrix shared by the state and every column of J and solved through its 5 x 5
Schur complement (A = [[0, I], [A21, A22]] for x = (w, w_dot)); A is re-evaluated every 20
steps and after a failed corrector, the convergence test is LSODE's, and the rate estimate is
carried from step to step.
The error norm is the largest RMS of four groups (x, J, the integrals, the slip gradient).

There is no Python call per step: from t_out[0] to t_out[-1] is one compiled call.
Inside it only the step budget applies; the time budget is checked by the caller.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from slipplan.model.dynamics import N_STATE, state_jacobian
from slipplan.simulation.augmented import augmented_rhs, augmented_rhs_into, control_vector
from slipplan.simulation.integrators.base import Attempt, SimulationStatus, System
from slipplan.simulation.integrators.bdf_differences import (
    ALPHA,
    MAX_ORDER,
    change_d,
    interpolate,
    predict,
    update_differences,
)
from slipplan.simulation.integrators.bdf_newton import newton_matrix, newton_update, norm, weights

NEWTON_MAXITER = 3  # LSODE's maxcor
NEWTON_SHRINK = 0.25  # LSODE's step factor after a failed corrector with a fresh Jacobian
MIN_FACTOR = 0.2
MAX_FACTOR = 10.0
MIN_GAIN = 1.1  # a step factor in [1, MIN_GAIN) after an accepted step keeps step and order
ERROR_CONST = 1.0 / np.arange(1, MAX_ORDER + 2)

SUCCESS, WORK_LIMIT, FAILED = 0, 1, 2
EPS = np.finfo(np.float64).eps
JACOBIAN_MAX_AGE = 20  # accepted steps between Jacobian evaluations (LSODE's msbp)
LOCATES_SWITCHES = False  # dense grids get simulate's switch refinement
TIGHTENS_ATOL = True  # the optimizer's tighter atol keeps it off its xtol stall (docs/integrators.md)


@njit(cache=True, error_model="numpy")
def _factor(error_norm, exponent):
    return np.inf if error_norm == 0.0 else error_norm ** (-1.0 / exponent)


@njit(cache=True, error_model="numpy")
def _initial_step(t0, z0, f0, weight, model_args):
    """scipy's select_initial_step for a first-order method, on the controlled components."""
    p, lam, order, omega, n_sens = model_args
    d0 = norm(z0, weight, n_sens)
    d1 = norm(f0, weight, n_sens)
    h0 = 1e-6 if d0 < 1e-5 or d1 < 1e-5 else 0.01 * d0 / d1
    f1 = augmented_rhs(t0 + h0, z0 + h0 * f0, p, lam, order, omega, n_sens)
    d2 = norm(f1 - f0, weight, n_sens) / h0
    if d1 <= 1e-15 and d2 <= 1e-15:
        h1 = max(1e-6, h0 * 1e-3)
    else:
        h1 = (0.01 / max(d1, d2)) ** 0.5
    return min(100.0 * h0, h1)


@njit(cache=True, error_model="numpy")
def _corrector(t_new, z_pred, psi, c, newton, weight, tol, rate, p, lam, order, omega, n_sens, work):
    """The simultaneous corrector of the BDF equation d = c F(z_pred + d) - psi.

    Newton's iteration with the matrix diag(I - c A, ..., I - c A, I), one factored
    10 x 10 matrix for the state and every column of J (the terms dA/dx J are left out,
    which only slows convergence).  LSODE's test: converged when |dz| min(1, 1.5 rate)
    <= tol, with the rate estimate carried from step to step; diverged when |dz| doubles.
    ``work`` holds the iterate, d, f and the update (4 rows, one per step, reused).
    Returns (converged, iterations, d, rate), d a view of ``work``.
    """
    z, d, f, dz = work[0], work[1], work[2], work[3]
    z[:] = z_pred
    d[:] = 0.0
    norm_old = 0.0
    for k in range(NEWTON_MAXITER):
        augmented_rhs_into(t_new, z, p, lam, order, omega, n_sens, f)
        norm = newton_update(f, z, d, dz, psi, c, newton, weight, n_sens)
        if not math.isfinite(norm) or (k > 0 and norm > 2.0 * norm_old):
            return False, k + 1, d, rate
        if k > 0:
            rate = max(0.2 * rate, norm / norm_old)
        if norm * min(1.0, 1.5 * rate) <= tol:
            return True, k + 1, d, rate
        norm_old = norm
    return False, NEWTON_MAXITER, d, rate


@njit(cache=True, error_model="numpy")
def _integrate(t_out, z0, p, lam, order, omega, n_sens, rtol, atol, max_steps, max_order):
    """Integrate the augmented system from t_out[0], returning z at every t_out.

    One compiled loop, kept whole: its state (step, order, difference array, Newton matrix and
    its c, Jacobian age, rate estimate) is a dozen variables that each piece of a split would
    take and give back, and the loop reads top to bottom as scipy's BDF step does.

    The order stays at most ``max_order`` (<= MAX_ORDER; LSODE's maxord).
    Returns (z_out, status, steps, rhs calls, Jacobians, step_x), status SUCCESS, WORK_LIMIT or
    FAILED; rows of z_out past a failure are NaN.  step_x holds (t, x) at the start and at every
    accepted step, one row each (the path the constraint tasks are checked on).
    """
    nz = z0.shape[0]
    n_out = t_out.shape[0]
    z_out = np.full((n_out, nz), np.nan)
    z_out[0] = z0
    t, t_end = t_out[0], t_out[-1]
    weight = np.empty(nz)
    f0 = augmented_rhs(t, z0, p, lam, order, omega, n_sens)
    weights(atol, rtol, z0, weight)
    h_abs = _initial_step(t, z0, f0, weight, (p, lam, order, omega, n_sens))
    n_rhs, n_jac = 2, 1
    diffs = np.zeros((MAX_ORDER + 3, nz))
    diffs[0] = z0
    diffs[1] = h_abs * f0
    k_ord, n_equal, steps, j_out, jac_age = 1, 0, 0, 1, 0
    a = state_jacobian(z0[:N_STATE], control_vector(t, lam, order, omega), p)
    newton = np.empty((2, N_STATE // 2, N_STATE // 2))  # the factors of I - c A
    m_c = np.nan  # the c of newton
    rate = 0.7  # LSODE's initial convergence rate estimate
    z_pred = np.empty(nz)
    work = np.empty((4, nz))  # the corrector's buffers
    psi = np.empty(nz)
    step_x = np.empty((64, N_STATE + 1))
    step_x[0, 0] = t
    step_x[0, 1:] = z0[:N_STATE]
    n_acc = 1
    while t < t_end:
        if steps >= max_steps:
            return z_out, WORK_LIMIT, steps, n_rhs, n_jac, step_x[:n_acc]
        if h_abs < 10.0 * EPS * max(abs(t), 1.0) or not math.isfinite(h_abs):
            return z_out, FAILED, steps, n_rhs, n_jac, step_x[:n_acc]
        steps += 1
        if t + h_abs >= t_end or t_end - (t + h_abs) < 1e-12 * max(1.0, abs(t_end)):
            change_d(diffs, k_ord, (t_end - t) / h_abs)
            h_abs, n_equal = t_end - t, 0
        h = h_abs
        t_new = t_end if h == t_end - t else t + h
        predict(diffs, k_ord, z_pred, psi, atol, rtol, weight)
        c = h / ALPHA[k_ord]
        if c != m_c:
            newton_matrix(a, c, newton)
            m_c = c
        tol = 0.5 / ((k_ord + 2) * ERROR_CONST[k_ord])  # the corrector's share of the error test
        ok, n_iter, d, rate = _corrector(
            t_new, z_pred, psi, c, newton, weight, tol, rate, p, lam, order, omega, n_sens, work
        )
        n_rhs += n_iter
        if not ok:
            if jac_age > 0:  # retry with the Jacobian at the predicted state
                a = state_jacobian(z_pred[:N_STATE], control_vector(t_new, lam, order, omega), p)
                n_jac += 1
                jac_age, m_c = 0, np.nan
            else:
                h_abs *= NEWTON_SHRINK
                change_d(diffs, k_ord, NEWTON_SHRINK)
                n_equal = 0
            continue
        safety = 0.9 * (2 * NEWTON_MAXITER + 1) / (2 * NEWTON_MAXITER + n_iter)
        error_norm = ERROR_CONST[k_ord] * norm(d, weight, n_sens)
        if not math.isfinite(error_norm) or error_norm > 1.0:
            factor = MIN_FACTOR
            if math.isfinite(error_norm):
                factor = max(MIN_FACTOR, safety * error_norm ** (-1.0 / (k_ord + 1)))
            h_abs *= factor
            change_d(diffs, k_ord, factor)
            n_equal = 0
            continue
        t = t_new
        update_differences(diffs, k_ord, d)
        if n_acc == step_x.shape[0]:
            step_x = np.concatenate((step_x, np.empty_like(step_x)))
        step_x[n_acc, 0] = t
        step_x[n_acc, 1:] = diffs[0, :N_STATE]
        n_acc += 1
        while j_out < n_out and t_out[j_out] <= t:
            z_out[j_out] = diffs[0] if t_out[j_out] == t else interpolate(diffs, k_ord, t, h, t_out[j_out])
            j_out += 1
        jac_age += 1
        if jac_age >= JACOBIAN_MAX_AGE:  # LSODE's msbp: a fresh Jacobian every 20 steps
            a = state_jacobian(diffs[0, :N_STATE], control_vector(t, lam, order, omega), p)
            n_jac += 1
            jac_age, m_c = 0, np.nan
        n_equal += 1
        if n_equal < k_ord + 1:
            continue
        k_new, factor = _next_order(diffs, k_ord, max_order, error_norm, weight, n_sens, safety)
        n_equal = 0
        if 1.0 <= factor < MIN_GAIN and k_new == k_ord:  # a gain under 10 %: keep the step
            continue
        k_ord = k_new
        h_abs *= factor
        change_d(diffs, k_ord, factor)
    return z_out, SUCCESS, steps, n_rhs, n_jac, step_x[:n_acc]


@njit(cache=True, error_model="numpy")
def _next_order(diffs, k_ord, max_order, error_norm, weight, n_sens, safety):
    """The order (k - 1, k or k + 1) that allows the largest next step, and that step's factor."""
    factors = np.zeros(3)  # 0: order not available
    factors[1] = _factor(error_norm, k_ord + 1)
    if k_ord > 1:
        factors[0] = _factor(ERROR_CONST[k_ord - 1] * norm(diffs[k_ord], weight, n_sens), k_ord)
    if k_ord < max_order:
        factors[2] = _factor(ERROR_CONST[k_ord + 1] * norm(diffs[k_ord + 2], weight, n_sens), k_ord + 2)
    delta = int(np.argmax(factors)) - 1
    return k_ord + delta, min(MAX_FACTOR, safety * factors[delta + 1])


_STATUS = {
    SUCCESS: SimulationStatus.success,
    WORK_LIMIT: SimulationStatus.work_limit,
    FAILED: SimulationStatus.failed,
}


def integrate(system: System, z0: np.ndarray, t_out: np.ndarray) -> Attempt:
    """z at every t_out from z0 at t_out[0], in one compiled call."""
    z, code, steps, n_rhs, n_jac, step_x = _integrate(
        np.ascontiguousarray(t_out, dtype=float),
        z0,
        *system.args,
        system.rtol,
        system.atol,
        system.max_steps,
        MAX_ORDER,
    )
    status = _STATUS[code]
    message = status.value if status is not SimulationStatus.success else "Integration successful."
    if status is SimulationStatus.success and not np.all(np.isfinite(z)):
        status, message = SimulationStatus.failed, "the state became non-finite"
    return Attempt(t_out, z, status, f"BDF: {message}", (steps, n_rhs, n_jac), step_x=step_x)
