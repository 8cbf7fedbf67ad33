"""The integrator backends: the compiled BDF against LSODA and Radau, its linear algebra, its budgets."""

import dataclasses

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slipplan.model.params import SlipModel
from slipplan.model.surfaces import SURFACES
from slipplan.planning import plan
from slipplan.simulation.augmented import augmented_size
from slipplan.simulation.integrators import METHODS, bdf, bdf_newton
from slipplan.simulation.simulate import IntegratorOptions, SimulationStatus, simulate
from tests.conftest import paper_problem

REFERENCE = IntegratorOptions(integrator="Radau", rtol=1e-10, atol=1e-12, max_simulation_s=None)  # no clock


def relative(a, b):
    return np.linalg.norm(np.asarray(a) - np.asarray(b)) / np.linalg.norm(b)


def bdf_options(rtol=1e-8, **kw):
    return IntegratorOptions(integrator="BDF", rtol=rtol, atol=1e-2 * rtol, fallback=None, **kw)


def test_every_backend_is_selectable_by_name():
    assert set(METHODS) == {"BDF", "LSODA", "Radau"}
    for method in METHODS:
        assert IntegratorOptions(integrator=method).integrator == method


@settings(max_examples=100, deadline=None)
@given(st.integers(0, 2**32 - 1), st.floats(1e-10, 1e-1), st.floats(0.0, 10.0), st.integers(0, 3))
def test_the_newton_update_solves_with_i_minus_c_a_in_every_block(seed, c, log_scale, n_sens):
    """(I - c A) dz = r for the state and each column of J, A = [[0, I], [A21, A22]] as for x = (w, w_dot).

    A's lower half up to 1e10, as near a wheel's stick on ice (docs/integrators.md); the Schur-complement
    solve is backward stable there (measured worst 8e-16 over 3,000 random cases).
    """
    rng = np.random.default_rng(seed)
    a = np.zeros((10, 10))
    a[:5, 5:] = np.eye(5)
    a[5:] = rng.normal(size=(5, 10)) * 10.0**log_scale
    r = rng.normal(size=augmented_size(n_sens))
    newton = np.empty((2, 5, 5))
    bdf_newton.newton_matrix(a, c, newton)
    zero = np.zeros(r.size)
    dz = np.empty(r.size)
    bdf_newton.newton_update(zero, zero.copy(), zero.copy(), dz, -r, c, newton, np.ones(r.size), n_sens)
    m = np.eye(10) - c * a
    for blk in range(n_sens + 1):
        block = slice(10 * blk, 10 * blk + 10)
        backward = np.linalg.norm(m @ dz[block] - r[block]) / (np.linalg.norm(m) * np.linalg.norm(dz[block]))
        assert backward < 1e-12, blk
    np.testing.assert_array_equal(dz[10 * (n_sens + 1) :], r[10 * (n_sens + 1) :])  # the identity rows


@pytest.mark.parametrize("max_order", [1, 2, 3])
def test_the_bdf_observed_order_of_convergence_is_its_order(fig3, max_order):
    """Error against steps on a smooth stretch of the Fig. 3 motion (t = 1..4 s, no switch): slope -k."""
    dense = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, n_output=41, sensitivity=False)
    j = np.searchsorted(dense.t, 1.0)
    assert not [s for s in dense.switches if s.time > dense.t[j]]
    z0 = np.zeros(augmented_size(0))
    z0[:10] = dense.x[j]
    t_out = np.array([dense.t[j], fig3.basis.horizon])
    model = (fig3.model.pack(), fig3.lambda0, fig3.basis.order, fig3.basis.omega, 0)

    def run(rtol, k):
        z, code, steps, _, _, _ = bdf._integrate(
            t_out, z0, *model, rtol, np.full(z0.size, 1e-2 * rtol), 10**7, k
        )
        assert code == bdf.SUCCESS
        return z[-1, :10], steps

    reference, _ = run(1e-13, bdf.MAX_ORDER)
    rtols = np.geomspace(1e-6, 1e-9, 4) if max_order == 1 else np.geomspace(1e-8, 1e-11, 4)
    errors, steps = zip(
        *[(relative(x, reference), n) for x, n in (run(r, max_order) for r in rtols)], strict=True
    )
    slope = np.polyfit(np.log(steps), np.log(errors), 1)[0]
    assert abs(slope + max_order) < 0.25


def test_the_compiled_bdf_converges_to_radau_as_rtol_tightens(fig3):
    """x(T) and J(T) of the BDF path approach Radau at rtol 1e-10, and agree with it to 1e-6 there."""
    ref = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, options=REFERENCE)
    errors = []
    for rtol in (1e-8, 1e-10):
        new = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, options=bdf_options(rtol))
        assert new.success and new.method == "BDF"
        errors.append((relative(new.x_final, ref.x_final), relative(new.jacobian, ref.jacobian)))
        integrals = [new.integrals[k] for k in ref.integrals]
        np.testing.assert_allclose(integrals, list(ref.integrals.values()), rtol=1e-6)
    assert errors[1][0] < errors[0][0] and errors[1][1] < errors[0][1]
    assert max(errors[1]) < 1e-6


def test_the_compiled_bdf_agrees_with_lsoda_at_the_default_rtol_on_fig3(fig3):
    lsoda = simulate(
        fig3.model, fig3.basis, fig3.lambda0, fig3.x0, options=IntegratorOptions(integrator="LSODA")
    )
    assert lsoda.method == "LSODA"
    new = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, options=bdf_options())
    assert relative(new.x_final, lsoda.x_final) < 1e-6
    assert relative(new.jacobian, lsoda.jacobian) < 1e-6


@pytest.mark.parametrize("surface", ["asphalt_dry", "snow"])
def test_the_bdf_dense_path_locates_the_switches_of_radau_events_to_1e_7_s_at_rtol_1e_10(fig3, surface):
    """At the default rtol they are 2e-6 s apart on the slow crossing at t = 3.68 s (asphalt), and on
    snow BDF sees wheel 2 drive in (0, 0.2 us), where v_R = 5e-10 m/s is below the state's atol."""
    model = SlipModel(surface=SURFACES[surface])
    lam = fig3.lambda0 + np.array([0.1, 0.05, 0.0, 0.02, 0.0, -0.1, 0.0, 0.05, 0.0, 0.0])
    grid = {"n_output": 201, "sensitivity": False}
    new = simulate(model, fig3.basis, lam, fig3.x0, **grid, options=bdf_options(1e-10))
    events = simulate(model, fig3.basis, lam, fig3.x0, **grid, options=REFERENCE)  # Radau: by events
    assert new.success and new.switches
    assert [(s.wheel, s.mode) for s in new.switches] == [(s.wheel, s.mode) for s in events.switches]
    np.testing.assert_allclose([s.time for s in new.switches], [s.time for s in events.switches], atol=1e-7)


def test_the_bdf_path_ends_at_its_step_budget_with_a_status(fig3):
    res = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, options=bdf_options(max_steps=20))
    assert res.status is SimulationStatus.work_limit and res.message.startswith("BDF:")
    assert res.jacobian is None


@pytest.mark.parametrize("method", ["BDF", "LSODA"])
def test_planning_fig3_converges_with_either_backend(fig3_options, fig3, method):
    options = dataclasses.replace(
        fig3_options, simulation=dataclasses.replace(fig3_options.simulation, integrator=method)
    )
    result = plan(fig3, options)
    assert result.status.name == "converged" and result.n_fallbacks == 0


@pytest.fixture(scope="module")
def surface_cases(fig3_options, fig3):
    """(surface, lambda) pairs: each paper figure's lambda0 and final lambda, and the Fig. 3 task on ice."""
    cases = []
    for name in ("fig3", "fig4", "fig5", "fig6"):
        problem, options = paper_problem(name)
        cases.append((name, problem, problem.lambda0))
        cases.append((name, problem, plan(problem, options).lam))
    ice = dataclasses.replace(fig3, model=SlipModel(surface=SURFACES["ice"]))
    robust = dataclasses.replace(fig3_options, method="robust")
    cases += [("ice", ice, ice.lambda0), ("ice", ice, plan(ice, robust).lam)]
    return cases


@pytest.mark.parametrize("reference", ["LSODA", pytest.param("Radau", marks=pytest.mark.slow)])
def test_the_bdf_path_agrees_with_tight_lsoda_and_radau_to_1e_6_on_every_surface(reference, surface_cases):
    """x(T), J(T) and the four integrals at the default rtol, against rtol 1e-10 (lambda0, final lambda)."""
    tight = IntegratorOptions(integrator=reference, rtol=1e-10, atol=1e-12, max_simulation_s=None)
    for name, problem, lam in surface_cases:
        new = simulate(problem.model, problem.basis, lam, problem.x0)
        ref = simulate(problem.model, problem.basis, lam, problem.x0, options=tight)
        assert new.success and new.method == "BDF" and ref.success, name
        assert relative(new.x_final, ref.x_final) < 1e-6, name
        assert relative(new.jacobian, ref.jacobian) < 1e-6, name
        for key, value in ref.integrals.items():
            assert abs(new.integrals[key] - value) < 1e-6 * abs(value), (name, key)


def test_a_radau_held_step_has_the_same_bits_at_one_and_two_blas_threads():
    """The held interval from rest with its linearisation (the one that needs Radau in a sampled loop)."""
    from threadpoolctl import threadpool_limits

    from slipplan.simulation.sampled import held_step

    problem, _ = paper_problem("fig3")
    radau = IntegratorOptions(integrator="Radau", fallback=None)
    steps = []
    for threads in (1, 2):
        with threadpool_limits(limits=threads, user_api="blas"):
            steps.append(held_step(problem.model, np.array([0.3, 0.2]), problem.x0, 0.05, linearise=True,
                                   options=radau))  # fmt: skip
    assert steps[0].success and steps[1].success
    for name in ("x", "A", "B"):
        assert np.array_equal(getattr(steps[0], name), getattr(steps[1], name)), name
