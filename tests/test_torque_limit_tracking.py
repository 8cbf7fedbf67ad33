"""nmpc's steps within the actuators (slipplan/tracking/limits.py): the bounded least-squares steps."""

import numpy as np
import pytest
from scipy.optimize import minimize

from slipplan.planning import plan
from slipplan.tracking.controllers import CONTROLLERS
from slipplan.tracking.limits import AIM_SHARE, held_rows, limited_step, limited_tail_step
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import sample_plan
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_problem

LIMIT = 3.0


def problem(seed: int):
    rng = np.random.default_rng(seed)
    j1, e1 = rng.normal(size=(3, 10)), rng.normal(size=3)
    hold = rng.normal(scale=0.5, size=(20, 5))
    lam = rng.normal(scale=0.5, size=10)
    return j1, e1, 1e-3, lam, held_rows(hold)


@pytest.mark.parametrize("seed", range(4))
def test_the_limited_nmpc_step_keeps_every_held_torque_within_the_limit_and_is_the_qps_minimum(seed):
    j1, e1, mu, lam, rows = problem(seed)
    offset = np.zeros(rows.shape[0])
    free = -j1.T @ np.linalg.solve(j1 @ j1.T + mu * np.eye(3), e1)
    assert np.max(np.abs(rows @ (lam + free))) > LIMIT / 4  # the bounds are active
    d = limited_step(j1, e1, mu, lam, rows, offset, LIMIT / 4)
    assert np.max(np.abs(rows @ (lam + d))) <= LIMIT / 4 * (1 + 1e-9)

    def cost(x):
        return float(np.sum((j1 @ x + e1) ** 2) + mu * x @ x)

    bound = LIMIT / 4 * (1 - AIM_SHARE)
    other = minimize(cost, np.zeros(10), method="trust-constr",
                     constraints=[{"type": "ineq", "fun": lambda x: np.concatenate(
                         [bound - rows @ (lam + x), bound + rows @ (lam + x)])}],
                     options={"gtol": 1e-12, "xtol": 1e-14, "maxiter": 5000})  # fmt: skip
    assert cost(d) <= cost(other.x) + 1e-7


def test_where_no_bound_is_active_the_limited_step_is_the_damped_least_squares_step():
    j1, e1, mu, lam, rows = problem(7)
    d = limited_step(j1, e1, mu, lam, rows, np.zeros(rows.shape[0]), 1e6)
    free = -j1.T @ np.linalg.solve(j1 @ j1.T + mu * np.eye(3), e1)
    np.testing.assert_allclose(d, free, rtol=1e-6, atol=1e-9)


def test_the_limited_tail_step_bounds_each_held_torque_and_is_the_bounded_least_squares_minimum():
    rng = np.random.default_rng(2)
    g, e1, held = rng.normal(size=(3, 8)), 5 * rng.normal(size=3), rng.normal(scale=0.5, size=(4, 2))
    free = np.linalg.solve(g.T @ g + 1e-4 * np.eye(8), g.T @ e1)
    assert np.max(np.abs(held.ravel() - free)) > 1.0  # the bounds are active
    s = limited_tail_step(g, e1, 1e-4, held, 1.0)
    assert np.max(np.abs(held.ravel() - s)) <= 1.0

    def cost(x):
        return float(np.sum((g @ x - e1) ** 2) + 1e-4 * x @ x)

    bound = 1.0 - AIM_SHARE
    box = list(zip(held.ravel() - bound, held.ravel() + bound, strict=True))
    other = minimize(cost, np.zeros(8), method="L-BFGS-B", bounds=box, options={"ftol": 1e-15, "gtol": 1e-12})
    assert cost(s) <= cost(other.x) + 1e-7


@pytest.mark.parametrize("name", ["nmpc", "adaptive_nmpc"])
def test_nmpc_never_asks_for_more_than_the_torque_limit_where_its_terminal_steps_alone_did(name):
    """Table 3 case 2(a)'s plan (up to 2.85 N m) on dry asphalt: the unbounded steps were clipped."""
    problem_2a, options = paper_problem("table3_2a")
    lam = plan(problem_2a, options, n_output=0).lam
    reference = sample_plan(problem_2a, lam, 0.05, tol=options.tol, options=options.simulation)
    truth = true_model(problem_2a.model, Mismatch(surface="asphalt_dry"))
    module = CONTROLLERS[name]
    loop = closed_loop(reference, module.Controller(reference, module.Settings()), truth, TrackingOptions())
    assert not loop.saturated.any()
    assert 0.999 * LIMIT <= np.max(np.abs(loop.u)) <= LIMIT  # the bounded step ran: it plans to the limit


def test_where_the_discs_clearances_and_the_limit_cannot_both_hold_the_step_keeps_the_limit():
    j1, e1, mu, lam, rows = problem(5)
    offset = np.zeros(rows.shape[0])
    impossible = (np.ones((1, 10)), np.array([1e6]))  # a clearance no step within the bounds reaches
    d = limited_step(j1, e1, mu, lam, rows, offset, LIMIT / 4, floor=impossible)
    np.testing.assert_array_equal(d, limited_step(j1, e1, mu, lam, rows, offset, LIMIT / 4))
    assert np.max(np.abs(rows @ (lam + d))) <= LIMIT / 4 * (1 + 1e-9)
