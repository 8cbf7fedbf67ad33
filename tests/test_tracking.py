"""Closed-loop tracking: the sampled map, the reference, the controllers, the loop and its CLI."""

import functools
from pathlib import Path

import numpy as np
import pytest
import scipy.linalg

from slipplan.analysis.mismatch_matrix import Matrix, mismatches
from slipplan.analysis.tracking import cell_rows
from slipplan.app.track import main as track_main
from slipplan.model.basis import FourierBasis
from slipplan.model.dynamics import output
from slipplan.planning.planner import plan
from slipplan.simulation.options import IntegratorOptions
from slipplan.simulation.sampled import held_step, predict
from slipplan.simulation.simulate import simulate
from slipplan.tracking.controllers import CONTROLLERS, nmpc, tvlqr
from slipplan.tracking.loop import closed_loop
from slipplan.tracking.options import TrackingOptions
from slipplan.tracking.reference import endpoint_jacobian, sample_plan
from slipplan.tracking.truth import Mismatch, true_model
from tests.conftest import paper_problem

TIGHT = IntegratorOptions(rtol=1e-12, atol=1e-14)


@functools.cache
def planned(name: str = "fig3"):
    problem, options = paper_problem(name)
    result = plan(problem, options, n_output=0)
    assert result.converged
    return problem, result.lam


@functools.cache
def reference(name: str = "fig3", hold: str = "corrected"):
    problem, lam = planned(name)
    return sample_plan(problem, lam, 0.05, hold)


def run(controller: str, mismatch=Mismatch(), options=TrackingOptions(), ref=None, **settings):
    ref = reference() if ref is None else ref
    module = CONTROLLERS[controller]
    plant = true_model(ref.problem.model, mismatch)
    loop = closed_loop(ref, module.Controller(ref, module.Settings(**settings)), plant, options)
    y = output(loop.x[-1], plant.pack())
    return loop, float(np.hypot(*(y[:2] - ref.problem.target[:2])))


def test_tvlqr_gains_converge_to_the_discrete_are_gain_on_a_time_invariant_system():
    ts = 0.1  # a double integrator per axis, sampled
    a = np.kron(np.eye(2), np.array([[1.0, ts], [0.0, 1.0]]))
    b = np.kron(np.eye(2), np.array([[0.5 * ts**2], [ts]]))
    q, r = np.diag([10.0, 1.0, 5.0, 0.5]), np.diag([1.0, 2.0])
    p = scipy.linalg.solve_discrete_are(a, b, q, r)
    k_inf = np.linalg.solve(r + b.T @ p @ b, b.T @ p @ a)
    for horizon, close in ((5, False), (400, True)):
        k = tvlqr.gains(
            np.repeat(a[None], horizon, 0), np.repeat(b[None], horizon, 0), q, r, np.zeros((4, 4))
        )
        assert np.allclose(k[0], k_inf, rtol=1e-9, atol=1e-12) is close
    np.testing.assert_allclose(k[0], k_inf, rtol=1e-9, atol=1e-12)


def test_held_step_linearisation_matches_finite_differences_of_the_sampled_map():
    ref = reference()
    k = 30  # mid-manoeuvre, wheels slipping
    model, x, u = ref.problem.model, ref.x[k], ref.u[k]
    step = held_step(model, u, x, 0.05, linearise=True, options=TIGHT)
    fd_a = np.empty((10, 10))
    for i in range(10):
        h = 1e-5 * max(1.0, abs(x[i]))
        e = np.zeros(10)
        e[i] = h
        plus, minus = (
            held_step(model, u, x + e, 0.05, options=TIGHT),
            held_step(model, u, x - e, 0.05, options=TIGHT),
        )
        fd_a[:, i] = (plus.x - minus.x) / (2 * h)
    fd_b = np.empty((10, 2))
    for i in range(2):
        e = np.zeros(2)
        e[i] = 1e-5
        fd_b[:, i] = (
            held_step(model, u + e, x, 0.05, options=TIGHT).x
            - held_step(model, u - e, x, 0.05, options=TIGHT).x
        ) / 2e-5
    np.testing.assert_allclose(step.A, fd_a, rtol=1e-5, atol=1e-7 * np.abs(step.A).max())
    np.testing.assert_allclose(step.B, fd_b, rtol=1e-5, atol=1e-7 * np.abs(step.B).max())


def test_a_held_step_is_the_simulation_of_a_constant_torque():
    problem, _ = planned()
    u = np.array([0.3, -0.2])
    basis = FourierBasis(0, 0.05)  # a constant basis over one interval
    sim = simulate(problem.model, basis, u, problem.x0, sensitivity=False, options=TIGHT)
    np.testing.assert_allclose(
        held_step(problem.model, u, problem.x0, 0.05, options=TIGHT).x, sim.x_final, rtol=1e-9, atol=1e-12
    )


def test_the_prediction_from_a_later_time_continues_the_simulation():
    problem, lam = planned()
    sim = simulate(
        problem.model, problem.basis, lam, problem.x0, n_output=5, sensitivity=False, options=TIGHT
    )
    j = np.searchsorted(sim.t, 1.0)
    pred = predict(problem.model, problem.basis, lam, sim.x[j], np.array([sim.t[j], 4.0]), options=TIGHT)
    np.testing.assert_allclose(pred.x[-1], sim.x_final, rtol=1e-7, atol=1e-9)
    assert np.all(pred.J[0] == 0)  # dx(t0)/dlambda = 0: the start is measured, not planned


def test_mean_rows_are_the_mean_of_the_fourier_rows_over_the_interval():
    basis = FourierBasis(3, 4.0)
    a, b = np.array([0.0, 1.3]), np.array([0.05, 1.35])
    for i in range(2):
        t = np.linspace(a[i], b[i], 20001)
        numeric = np.trapezoid(basis.rows(t), t, axis=0) / (b[i] - a[i])
        np.testing.assert_allclose(basis.mean_rows(a, b)[i], numeric, rtol=1e-8, atol=1e-10)


def test_the_corrected_hold_meets_the_target_the_left_hold_misses_by_the_zero_order_hold_figure():
    corrected, left = reference(), reference(hold="left")
    assert corrected.terminal_error < 1e-4 and corrected.corrections >= 1
    assert left.terminal_error > 0.1  # Fig. 3's plan, u(t_k) held for 50 ms: tens of centimetres
    problem = corrected.problem
    g = endpoint_jacobian(
        corrected.A, corrected.B, np.eye(3, 10) * np.array([[1], [1], [1 / problem.model.robot.half_axle]])
    )
    assert g.shape == (3, 2 * corrected.n_samples) and np.linalg.matrix_rank(g) == 3


@pytest.mark.parametrize("controller", ["open_loop", "tvlqr", "backstepping"])
def test_the_noise_free_nominal_closed_loop_equals_the_open_loop(controller):
    loop, error = run(controller)
    ref = reference()
    assert np.array_equal(loop.u, ref.u)  # the correction is exactly zero on the reference
    assert np.array_equal(loop.x, ref.x) and error < 1e-4


def test_nmpc_reproduces_its_plan_without_mismatch():
    _, error = run("nmpc")
    assert error < 1e-3


def test_nmpc_reduces_the_terminal_error_under_a_mass_error():
    _, open_loop = run("open_loop", Mismatch(mass_factor=1.1))
    _, closed = run("nmpc", Mismatch(mass_factor=1.1))
    assert open_loop > 0.25  # the plan alone: tens of centimetres off
    assert closed < 1e-3


def test_tvlqr_ends_within_a_centimetre_under_a_mass_error():
    for factor in (0.9, 1.1):
        _, error = run("tvlqr", Mismatch(mass_factor=factor))
        assert error < 1e-2


def test_the_applied_torques_replay_open_loop_to_the_same_end():
    loop, _ = run("nmpc", Mismatch(mass_factor=0.9))
    ref = reference()
    plant = true_model(ref.problem.model, Mismatch(mass_factor=0.9))
    x = ref.problem.x0
    for u in loop.u:
        x = held_step(plant, u, x, 0.05).x
    assert np.array_equal(x, loop.x[-1])


class Recorder:
    """A controller that records what it is sent and applies the reference."""

    def __init__(self, ref):
        self.ref, self.seen = ref, []

    def control(self, k, j, x):
        self.seen.append((k, j, x.copy()))
        return self.ref.u[k]


def test_noise_is_on_the_pose_only_reproducible_by_seed_and_a_late_measurement_is_the_previous_one():
    ref = reference()
    options = TrackingOptions(
        position_noise=0.01, heading_noise=0.01, seed=3, delay_samples=1, pose_filter=False
    )
    first = closed_loop(ref, Recorder(ref), ref.problem.model, options)
    again = closed_loop(ref, Recorder(ref), ref.problem.model, options)
    assert np.array_equal(first.measured, again.measured)
    noise = first.measured - first.x[:-1]
    assert np.all(noise[:, 3:] == 0) and 0.005 < np.std(noise[:, 0]) < 0.02
    recorder = Recorder(ref)
    closed_loop(ref, recorder, ref.problem.model, options)
    assert [(k, j) for k, j, _ in recorder.seen[:3]] == [(0, 0), (1, 0), (2, 1)]
    np.testing.assert_array_equal(recorder.seen[2][2], first.measured[1])


def test_a_torque_limit_clips_and_counts_the_saturated_samples():
    loop, _ = run("open_loop", options=TrackingOptions(torque_limit=0.2))
    assert np.all(np.abs(loop.u) <= 0.2)
    assert loop.saturated.any() and np.array_equal(
        loop.saturated, np.any(np.abs(reference().u) > 0.2, axis=1)
    )


def test_the_true_model_applies_each_mismatch_and_nothing_else():
    nominal = reference().problem.model
    heavy = true_model(nominal, Mismatch(mass_factor=1.2))
    assert heavy.robot.mass == pytest.approx(1.2 * nominal.robot.mass)
    assert heavy.normal_force == pytest.approx(1.2 * nominal.normal_force)  # F_Z = m g / 2 follows m
    assert heavy.robot.inertia == nominal.robot.inertia and heavy.surface == nominal.surface
    slick = true_model(nominal, Mismatch(surface="snow", c1_factor=0.9))
    assert slick.surface.c1 == pytest.approx(0.9 * 0.1946) and slick.surface.c2 == 94.129
    assert true_model(nominal, Mismatch()) == nominal


MATRIX = Matrix(
    ("open_loop",),
    ("asphalt_dry", "snow", "ice"),
    (0.9, 1.1, 1.2),
    (0.9, 0.95),
    (0.9, 1.1),
    (1e-9, 1e-7),
    0.01,
    0.0087,
    (1, 2),
)


def test_the_matrix_applies_each_mismatch_alone_and_skips_the_plans_own_surface():
    cells = mismatches(MATRIX, "asphalt_dry")
    assert len(cells) == 1 + 2 + 3 + 2 + 2 + 2 and cells[0].is_nominal
    assert [c.surface for c in cells[1:3]] == ["snow", "ice"]
    assert all(
        sum(
            getattr(c, f) != getattr(Mismatch(), f)
            for f in ("surface", "mass_factor", "c1_factor", "lateral_attenuation", "contact_speed_eps")
        )
        == 1
        for c in cells[1:]
    )


def test_an_unreachable_cell_is_flagged_by_its_columns_and_driven_with_the_loops_own_status():
    ref = reference("table3_2a")  # 5 m in 2 s: out of reach on ice
    factories = {"open_loop": lambda _ref: CONTROLLERS["open_loop"].Controller(ref)}
    factories["tvlqr"] = lambda _ref: CONTROLLERS["tvlqr"].Controller(ref)
    rows, loops = cell_rows(ref, Mismatch(surface="ice"), TrackingOptions(), factories)
    assert [r["status"] for r in rows] == ["completed", "completed"] and all(loop for _, _, loop, _ in loops)
    assert not any(r["reachable"] or r["plannable"] for r in rows)
    assert np.isfinite(rows[1]["position_error"]) and rows[0]["plannable_status"] == "infeasible"
    assert not rows[0]["reference_carriable"]  # the plan asks for more than ice's friction can give
    rows, _ = cell_rows(ref, Mismatch(mass_factor=1.1), TrackingOptions(), factories)
    assert [r["status"] for r in rows] == ["completed", "completed"] and rows[0]["reachable"]


def test_nmpc_settings_are_checked_by_their_dotted_key():
    with pytest.raises(ValueError, match=r"^controller.iterations: must be an integer in \[1, 100\]"):
        nmpc.Settings(iterations=0)


@pytest.mark.parametrize(
    "overrides, message",
    [
        (["tracking.sample_period=-1"], "tracking.sample_period: must be"),
        (["controller.iteratons=2"], "controller.iteratons: no such setting; did you mean 'iterations'?"),
        (["controller=lqr"], "controller=lqr: controller has no option 'lqr'; did you mean 'tvlqr'?"),
        (["truth.surface=mud"], "truth.surface: must be one of"),
        (["truth.lateral_attenuation=2"], "truth.lateral_attenuation: must be a finite number in (0, 1]"),
        (["truth.mass_factor=nan"], "truth.mass_factor: must be a finite number"),
        (["controller=tvlqr", "controller.r=0"], "controller.r: must be"),
        (["matrix.seeds=[1,-2]"], "tracking.seed: must be"),
        ([], "plan: give a stored run directory"),
    ],
)
def test_a_bad_tracking_key_exits_2_naming_it(overrides, message, capsys):
    plan_key = [] if not overrides else ["plan=results/runs/none"]
    with pytest.raises(SystemExit) as exit_:
        track_main([*plan_key, *overrides])
    assert exit_.value.code == 2
    err = capsys.readouterr().err
    assert err.startswith("slipplan-track: invalid config: ") and message in err and err.count("\n") == 1


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--matrix", "x"], "--matrix needs --out"),
        (["--matrix", "--chunks", "0", "--out", "o"], "--chunk must be"),
    ],
)
def test_a_bad_matrix_command_line_exits_2_saying_why(argv, message, capsys):
    with pytest.raises(SystemExit) as exit_:
        track_main(argv)
    assert exit_.value.code == 2 and message in capsys.readouterr().err


def test_the_sample_period_must_divide_the_horizon():
    problem, lam = planned()
    with pytest.raises(ValueError, match="tracking.sample_period: must divide the plan's T = 4 s"):
        sample_plan(problem, lam, 0.07)


def test_adaptive_nmpc_identifies_the_mass_and_ends_on_the_target():
    ref = reference()
    plant = true_model(ref.problem.model, Mismatch(mass_factor=1.1))
    controller = CONTROLLERS["adaptive_nmpc"].Controller(ref, CONTROLLERS["adaptive_nmpc"].Settings())
    loop = closed_loop(ref, controller, plant, TrackingOptions())
    y = output(loop.x[-1], plant.pack())
    np.testing.assert_allclose(controller.estimate, [1.0, 1.1], rtol=1e-3)  # friction scale, mass factor
    assert np.hypot(*(y[:2] - ref.problem.target[:2])) < 1e-6


def test_adaptive_nmpc_learns_another_surfaces_friction_where_nmpc_cannot():
    ref = reference("fig5")  # planned on wet cobblestones, driven on dry concrete
    _, fixed = run("nmpc", Mismatch(surface="concrete_dry"), ref=ref)
    _, adaptive = run("adaptive_nmpc", Mismatch(surface="concrete_dry"), ref=ref)
    assert fixed > 0.1 and adaptive < 0.02


def test_every_controller_has_the_interface_and_checks_its_settings():
    ref = reference()
    for name in CONTROLLERS:
        module = CONTROLLERS[name]
        assert isinstance(module.STATELESS, bool)
        u = module.Controller(ref, module.Settings()).control(0, 0, ref.x[0])
        assert np.asarray(u).shape == (2,)
    with pytest.raises(ValueError, match="^controller.adapt: must be true or false"):
        nmpc.Settings(adapt="yes")


def test_scaling_the_packed_friction_and_mass_equals_packing_the_scaled_model():
    import dataclasses

    from slipplan.model.params import with_friction_and_mass
    from slipplan.model.surfaces import SURFACES, Surface

    for name in ("asphalt_dry", "ice"):  # ice: c3 = 0, a monotone curve
        model = reference().problem.model
        model = dataclasses.replace(model, surface=SURFACES[name])
        s = model.surface
        scaled = dataclasses.replace(
            model,
            surface=Surface(s.name, 0.7 * s.c1, s.c2, 0.7 * s.c3),
            robot=dataclasses.replace(model.robot, mass=1.2 * model.robot.mass),
        )
        np.testing.assert_allclose(
            with_friction_and_mass(model.pack(), 0.7, 1.2, True), scaled.pack(), rtol=1e-14
        )


def test_the_matrix_figure_shows_the_tables_noise_free_errors_in_the_matrix_order(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import pandas as pd

    from slipplan.figures.tracking import matrix_grids, tracking_figure

    rows = []
    for name in ("fig3", "fig4"):
        for k, perturbation in enumerate(["mass x1.1", "snow", "none", "c1 x0.9", "asphalt_wet"]):
            for c, controller in enumerate(["tvlqr", "open_loop"]):
                for noisy in (False, True):
                    rows.append({"plan_run_id": name, "plan_experiment": name, "plan_surface": "asphalt_dry",
                                 "perturbation": perturbation, "controller": controller, "noisy": noisy,
                                 "status": "completed", "sample_period": 0.05,
                                 "position_error": 10.0 ** -(k + 3 * c) * (7 if noisy else 1)})  # fmt: skip
    table = pd.DataFrame(rows)
    grids = matrix_grids(table)
    assert list(grids) == ["open_loop", "tvlqr"]
    assert list(grids["tvlqr"].columns) == ["none", "asphalt_wet", "snow", "mass x1.1", "c1 x0.9"]
    assert grids["tvlqr"].loc["fig4 (asphalt_dry)", "snow"] == 10.0**-1
    written = tracking_figure(table, tmp_path / "tracking")
    assert all(Path(path).stat().st_size > 10_000 for path in written)


DUMMY = '''"""``dummy``: the reference's held torque, with a setting ``r`` bounded by its own module."""

from dataclasses import dataclass

from slipplan.validation import Interval, check_fields

LABEL = "dummy (u_ref held)"
STATELESS = True
BOUNDS = {"r": Interval(1.0, 2.0)}  # tvlqr's r is (0, 1e12]: each controller bounds its own


@dataclass(frozen=True)
class Settings:
    r: float = 1.5

    def __post_init__(self) -> None:
        check_fields("controller", self, BOUNDS)


class Controller:
    def __init__(self, reference, settings=Settings()):
        self.reference, self.failures = reference, 0

    def control(self, k, j, x_measured):
        return self.reference.u[k]
'''


def test_a_new_controller_is_one_module_and_one_registry_line(tmp_path, monkeypatch, capsys):
    """A controller module (here in tmp_path) and one entry of the registry put it in the config, the
    matrix, the figures and the docs' table; no other file names it."""
    import copy
    import dataclasses
    import importlib.util
    import sys

    import matplotlib
    import pandas as pd
    from hydra.core.config_store import ConfigStore

    from slipplan.analysis.tracking import track_plan
    from slipplan.app.track_config import compose_track, matrix_of, to_track_spec
    from slipplan.figures.tracking import matrix_grids, paths_figure, tracking_figure
    from tests.conftest import paper_spec

    matplotlib.use("Agg")
    (tmp_path / "dummy.py").write_text(DUMMY)
    name = "slipplan.tracking.controllers.dummy"
    module = importlib.util.module_from_spec(
        importlib.util.spec_from_file_location(name, tmp_path / "dummy.py")
    )
    module.__spec__.loader.exec_module(module)
    monkeypatch.setitem(sys.modules, name, module)
    monkeypatch.setitem(CONTROLLERS.names, "dummy", "dummy")  # the one registry line
    store = ConfigStore.instance()
    monkeypatch.setattr(store, "repo", copy.deepcopy(store.repo))  # the registration ends with the test

    spec = to_track_spec(compose_track(["plan=x", "controller=dummy", "controller.r=2"]))
    assert spec.controller == "dummy" and spec.settings == module.Settings(r=2.0)
    with pytest.raises(SystemExit):  # its own bound, under the key the user typed
        track_main(["plan=results/runs/none", "controller=dummy", "controller.r=0.5"])
    assert "controller.r: must be a finite number in [1, 2], got 0.5" in capsys.readouterr().err
    matrix = matrix_of(spec.resolved)
    assert matrix.controllers == (
        "learning",
        "open_loop",
        "tvlqr",
        "nmpc",
        "adaptive_nmpc",
        "backstepping",
        "dummy",
    )

    axes = dict(surfaces=(), mass_factor=(1.1,), lateral_attenuation=(), c1_factor=(), contact_speed_eps=())
    small = dataclasses.replace(matrix, controllers=("open_loop", "dummy"), seeds=(), **axes)
    run_spec, (_, lam) = paper_spec("fig3", "planner.stop_rule=first"), planned()
    summary = {"run_id": "fig3", "experiment": "fig3", "surface": run_spec.problem.model.surface.name,
               "final_error": 0.0}  # fmt: skip
    rows, frames = track_plan(
        run_spec, lam, summary, small, spec.options, spec.settings_of(small.controllers)
    )
    table = pd.DataFrame(rows)
    assert list(table["controller"]) == ["open_loop", "dummy"] * 2  # none, mass x1.1
    dummy, baseline = table[table["controller"] == "dummy"], table[table["controller"] == "open_loop"]
    assert list(dummy["position_error"]) == list(baseline["position_error"])  # it applied u_ref
    assert list(dummy["controller_failures"]) == [0, 0]

    assert list(matrix_grids(table)) == ["open_loop", "dummy"]
    tracking_figure(table, tmp_path / "tracking")
    trajectories = pd.concat(frames, ignore_index=True)
    assert paths_figure(table, trajectories, "fig3", "mass x1.1", tmp_path / "paths")

    scripts = Path(__file__).resolve().parents[1] / "scripts" / "doc_tables.py"
    doc_tables = importlib.util.module_from_spec(
        importlib.util.spec_from_file_location("doc_tables", scripts)
    )
    doc_tables.__spec__.loader.exec_module(doc_tables)
    head, rule, *_ = doc_tables.tracking_headline(table).splitlines()
    assert head == "| mismatch (no noise) | cells | open_loop | dummy (u_ref held) |"
    assert rule == "| --- | --- | --- | --- |"


def test_the_closed_loop_runs_on_the_references_grid_and_refuses_another_sample_period():
    ref = reference()
    assert ref.sample_period == 0.05 and np.array_equal(ref.t, np.arange(ref.n_samples + 1) * 0.05)
    with pytest.raises(ValueError, match=r"^tracking.sample_period: the reference is sampled at 0.05 s"):
        closed_loop(ref, Recorder(ref), ref.problem.model, TrackingOptions(sample_period=0.1))
