"""Nothing raises, nothing hangs, nothing lies.

Validation accepts a config or raises the error that names its key; an
accepted input ends in a typed status within its budget, never in an
exception; a failed run stores its best iterate and says so.
"""

import json
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slipplan.app.compose import compose_run
from slipplan.app.config import ConfigError, to_run_spec
from slipplan.app.store import stored_run_is_complete, summary_frame, write_run
from slipplan.app.workflow import validate_jobs
from slipplan.planning import PlannerOptions, PlanningProblem, Status, plan
from slipplan.simulation.simulate import IntegratorOptions, SimulationStatus, simulate
from slipplan.validation import LIMITS, InvalidValue
from tests.conftest import paper_problem

BIN = Path(sys.executable).parent
#: Scalar keys of the schema with a range in LIMITS (vector keys are drawn below).
SCALAR_KEYS = [
    k
    for k in LIMITS
    if k.split(".")[0] in ("robot", "surface", "model", "scenario", "basis", "planner", "n_output")
    and k not in ("planner.decay[0]", "planner.decay[1]", "model.energy_weight", "model.wheel_load")
    and not k.startswith(("scenario.start", "scenario.target", "scenario.obstacles", "basis.lambda0"))
]
ODD_NUMBERS = st.one_of(
    st.sampled_from([math.nan, math.inf, -math.inf, 0.0, -1.0, 1e-300, 1e300, 1e9, -1e9, 0.5, 2.0]),
    st.floats(allow_nan=False, allow_infinity=False, width=64),
    st.integers(-(10**7), 10**7),
)


def _override(key, value):
    if LIMITS[key].integer and isinstance(value, float) and value.is_integer() and abs(value) < 1e15:
        value = int(value)
    return f"{key}={float(value)!r}" if isinstance(value, float) else f"{key}={value}"


def _accepts(overrides):
    """The spec, or None after checking that the error names one of the overridden keys."""
    try:
        return validate_jobs(overrides, multirun=False)
    except ConfigError as err:
        keys = [o.split("=")[0].lstrip("+") for o in overrides]
        assert any(k in str(err) for k in keys), f"{err} names none of {keys}"
        return None


@settings(max_examples=150, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(key=st.sampled_from(SCALAR_KEYS), value=ODD_NUMBERS)
def test_validation_accepts_exactly_the_documented_range_or_names_the_key(key, value):
    custom = ["surface.name=custom"] if key.startswith("surface.") else []  # Table 2's own are fixed
    accepted = _accepts([*custom, _override(key, value)])
    if key == "model.c5":  # also needs c5 F_Z^2 < 1
        assert accepted is None or LIMITS[key].contains(value)
    else:
        assert (accepted is not None) == LIMITS[key].contains(value), (key, value)


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    key=st.sampled_from(
        ["scenario.target", "scenario.start_pose", "basis.lambda0_head", "model.energy_weight"]
    ),
    values=st.lists(ODD_NUMBERS, min_size=0, max_size=5),
)
def test_vector_settings_are_checked_entry_by_entry(key, values):
    text = "[" + ",".join(repr(float(v)) for v in values) + "]"
    accepted = _accepts([f"{key}={text}"])
    size = {"scenario.target": 3, "scenario.start_pose": 3, "model.energy_weight": 2}.get(key, len(values))
    ok = len(values) == size and all(LIMITS[key.replace("_head", "")].contains(v) for v in values)
    assert (accepted is not None) == ok


#: Command lines that would hang, raise or pass unchecked without their bounds: each is a named error.
REJECTED = [
    "scenario.T=1e6",
    "scenario.T=1e300",
    "scenario.T=inf",
    "basis.order=1000",
    "planner.decay=[2,0]",
    "planner.decay=[1e9,0]",
    "planner.decay=[0.5,1e9]",
    "planner.rtol=1e-20",
    "model.wheel_load=1e9",
    "surface.c1=1e9",
    "robot.inertia=1e-12",
    "n_output=1000000000",
    "basis.lambda0_head=[nan,0,0]",
    "basis.lambda0_tail=inf",
    "planner.decay=[nan,0]",
    "planner.atol=nan",
    "model.c4=nan",
    "model.c5=inf",
    "model.contact_speed_eps=nan",
    "model.energy_weight=[nan,1]",
    "surface.c2=nan",
    "robot.mass=inf",
    "surface.c1=-1",
    "surface.c3=-0.5",
    "planner.rtol=0.5",
    "scenario.T=${scenario.T}",
    "experiment=fig99",
    "experiment=foo",
    "experiment=",
    "+foo=1",
    "+planner.foo=1",
    "planner.secondary_rtol=-1",
    "planner.secondary_rtol=nan",
    "planner.secondary_max_iter=-5",
    "planner.tol=inf",
    "scenario.target=[1e300,0,0]",
    "scenario.target=[nan,0,0]",
    "objective=energy objective.decay1=nan",
]


@pytest.mark.parametrize("line", REJECTED)
def test_each_out_of_range_or_non_finite_command_line_is_a_named_config_error(line):
    overrides = line.split()
    with pytest.raises(ConfigError) as err:
        validate_jobs(overrides, multirun=False)
    key = overrides[-1].split("=")[0].lstrip("+")
    assert key.split(".")[-1] in str(err.value), str(err.value)


@pytest.mark.parametrize(
    "override, key",
    [("planner.atol=0", "planner.atol"), ("objective=slip objective.decay1=-1", "objective.decay1")],
)
def test_an_error_names_its_own_key_not_a_neighbour(override, key):
    with pytest.raises(ConfigError) as err:
        to_run_spec(compose_run(override.split()))
    assert str(err.value).startswith(f"{key}: ")


@pytest.mark.parametrize(
    "args, words",
    [
        (["experiment=fig99"], ["fig99", "fig3"]),  # the available presets are listed
        (["scenario.T=-1"], ["scenario.T"]),
        (["+planner.foo=1"], ["planner.foo"]),
        (["planner.integrator=bdf"], ["planner.integrator", "BDF", "LSODA", "Radau"]),
        (["-m", "surface=snow,ice", "planner.tol=2"], ["planner.tol"]),
    ],
)
@pytest.mark.e2e
def test_every_config_error_exits_2_with_one_line_and_no_traceback(tmp_path, args, words):
    res = subprocess.run(
        [BIN / "slipplan", *args, f"output_root={tmp_path}"], capture_output=True, text=True, timeout=120
    )
    assert res.returncode == 2 and "Traceback" not in res.stderr, res.stderr
    assert all(w in res.stderr for w in words), res.stderr
    assert not any(tmp_path.iterdir())


def test_a_multirun_validates_every_job_before_the_first_runs():
    assert validate_jobs(["surface=snow,ice", "basis.order=2,3"], multirun=True) == 4
    with pytest.raises(ConfigError, match="basis.order"):
        validate_jobs(["surface=snow,ice", "basis.order=2,30"], multirun=True)


# --- simulate and plan: typed statuses within budget, never an exception ------------------------

FAST = IntegratorOptions(max_simulation_s=None, max_steps=20_000)  # a step budget, no clock


@settings(max_examples=40, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    scale=st.sampled_from([0.0, 1e-12, 1e-3, 1.0, 10.0, 1e3, 1e6]),
    noise=st.lists(st.floats(-1, 1), min_size=10, max_size=10),
    speed=st.sampled_from([0.0, 1e-9, 1e-6, 1.0, 30.0]),
    surface=st.sampled_from(["asphalt_dry", "snow", "ice"]),
    dense=st.booleans(),
)
def test_simulate_ends_with_a_typed_status_within_its_budget(scale, noise, speed, surface, dense):
    problem = paper_problem("fig3" if surface == "asphalt_dry" else "fig6")[0]
    lam = scale * (problem.lambda0 + np.array(noise))
    x0 = problem.x0.copy()
    x0[5:] = speed * np.array(noise[:5])
    res = simulate(problem.model, problem.basis, lam, x0, n_output=51 if dense else 0, options=FAST)
    assert isinstance(res.status, SimulationStatus)
    assert res.n_steps <= FAST.max_steps and res.n_rhs <= 10 * FAST.max_steps + 20
    if res.success:
        assert np.all(np.isfinite(res.x)) and all(np.isfinite(v) for v in res.integrals.values())
    else:
        assert res.message and all(np.isnan(v) for v in res.integrals.values())


@pytest.mark.parametrize("bad", [np.nan, np.inf])
def test_a_non_finite_lambda_or_start_is_an_input_error_not_an_integrator_crash(fig3, bad):
    lam = fig3.lambda0.copy()
    lam[3] = bad
    with pytest.raises(InvalidValue, match="lambda"):
        simulate(fig3.model, fig3.basis, lam, fig3.x0)
    x0 = fig3.x0.copy()
    x0[6] = bad
    with pytest.raises(InvalidValue, match="x0"):
        simulate(fig3.model, fig3.basis, fig3.lambda0, x0)
    with pytest.raises(InvalidValue, match="scenario.target"):
        PlanningProblem(fig3.model, fig3.x0, np.array([bad, 0, 0]), fig3.basis, fig3.lambda0)


@settings(max_examples=12, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    surface=st.sampled_from(["asphalt_dry", "asphalt_wet", "snow", "ice"]),
    scenario=st.sampled_from(["fig_park", "task_park", "task_turn"]),
    objective=st.sampled_from(["none", "energy", "slip"]),
    order=st.integers(0, 3),
    target_x=st.sampled_from([0.0, 1.0, 5.0, 50.0, 5000.0]),
    T=st.sampled_from([0.5, 2.0, 6.0]),
    gamma0=st.sampled_from([0.1, 0.5, 1.0]),
    stop_rule=st.sampled_from(["first", "secondary"]),
)
def test_plan_ends_with_a_typed_status_and_stores_only_finite_numbers(
    tmp_path_factory, surface, scenario, objective, order, target_x, T, gamma0, stop_rule
):
    overrides = [
        f"surface={surface}",
        f"scenario={scenario}",
        f"objective={objective}",
        f"basis.order={order}",
        f"scenario.target=[{target_x},0,0]",
        f"scenario.T={T}",
        f"planner.decay=[{gamma0},0.1]",
        f"planner.stop_rule={stop_rule}",
        "planner.max_iter=6",
        "planner.secondary_max_iter=3",
        "planner.max_simulation_s=null",
        "planner.max_steps=20000",
        "n_output=51",
    ]
    spec = to_run_spec(compose_run(overrides))
    res = plan(spec.problem, spec.options, n_output=spec.n_output)
    assert isinstance(res.status, Status) and res.message
    assert res.iterations <= spec.options.max_iter + spec.options.secondary_max_iter + 1
    assert res.converged == (res.final_error < spec.options.tol)
    summary = summary_frame(spec, res).iloc[0]
    numbers = [summary[c] for c in ("final_error", "energy_int", "slip_int", "motion_int", "smooth_int")]
    if res.trajectory.success:
        assert all(np.isfinite(v) and abs(v) < 1e12 for v in numbers), numbers
    else:
        assert not res.converged
    out = write_run(spec, res, tmp_path_factory.mktemp("run"))
    assert stored_run_is_complete(out)


# --- regressions ---------------------------------------------------------------------------------


@pytest.fixture(scope="module")
def excess_work_lambda():
    """A λ needing excess work: iteration 14 of wet asphalt, order 4, energy, decay (0.5, 0.1)."""
    spec = to_run_spec(
        compose_run(["surface=asphalt_wet", "basis.order=4", "objective=energy", "planner.decay=[0.5,0.1]"])
    )
    options = PlannerOptions(decay=spec.options.decay, max_iter=14, secondary_max_iter=0)
    res = plan(spec.problem, options, n_output=0)
    assert res.iterations == 15 and res.log[-1].k == 14
    return spec.problem, res.lam


@pytest.mark.parametrize("method", ["LSODA", "BDF"])
def test_the_excess_work_reproducer_integrates_in_few_steps(excess_work_lambda, method):
    problem, lam = excess_work_lambda
    options = IntegratorOptions(integrator=method, fallback=None)
    res = simulate(problem.model, problem.basis, lam, problem.x0, options=options)
    assert res.success and res.method == method and res.fallback_from is None
    assert res.n_steps < 5_000  # 200,000 were not enough with atol 1e-10 on the sensitivities


def test_dense_simulations_near_lambda0_never_raise_in_switch_location():
    """The brentq bracket of the switch refinement: 9 of 1,326 such simulations raised before."""
    rng = np.random.default_rng(8)
    n_switches = 0
    for surface in ("fig3", "fig4", "fig5", "fig6"):
        problem = paper_problem(surface)[0]
        for _ in range(12):
            lam = problem.lambda0 * (1 + 0.3 * rng.standard_normal(problem.lambda0.size))
            res = simulate(problem.model, problem.basis, lam, problem.x0, n_output=101, sensitivity=False)
            assert res.success, res.message
            n_switches += len(res.switches)
    assert n_switches > 0


def test_the_radau_fallback_ends_at_its_time_budget(fig3):
    """An already expired deadline: Radau checks it at its first right-hand side."""
    res = simulate(fig3.model, fig3.basis, fig3.lambda0, fig3.x0, method="Radau",
                   options=IntegratorOptions(fallback=None), deadline=time.perf_counter())  # fmt: skip
    assert res.status is SimulationStatus.time_limit and "max_simulation_s" in res.message
    assert res.n_rhs == 0 and res.x.shape[0] == 1


#: The returned plan of a study run (asphalt_dry, task_park, order 4, energy) whose dense
#: trajectory stalled LSODA for 200,000 steps when its first step was sized by t = 1e-9 s.
DENSE_STALL_LAMBDA = [
    0.2736598622897034, -0.10576418289861797, -0.046209494689571626, -0.05255020498734957,
    -0.007596561249635372, -0.03565527630197884, -0.0020285143112923117, -0.026863706193993787,
    -0.0005299426307092668, 0.22719592669884012, -0.01803978186115205, 0.06519113823286754,
    -0.018950848997818685, 0.00963511456648212, -0.011515261176628015, 0.004111998158396051,
    -0.008028985095117075, 0.0025829479428931606,
]  # fmt: skip


@pytest.mark.parametrize("method", ["LSODA", "BDF"])
def test_the_dense_trajectory_that_stalled_lsoda_integrates_without_fallback(method):
    spec = to_run_spec(compose_run(["scenario=task_park", "basis.order=4", "objective=energy"]))
    p = spec.problem
    res = simulate(p.model, p.basis, np.array(DENSE_STALL_LAMBDA), p.x0, n_output=401, sensitivity=False,
                   options=IntegratorOptions(integrator=method, fallback=None))  # fmt: skip
    assert res.success and res.method == method and res.n_steps < 10_000


#: The returned plan of a study run (asphalt_dry, task_turn, order 3, k_s = 0.94) on whose dense grid
#: LSODA stalled from the first step 1e-10 s; its own guess integrates it.
RESTART_LAMBDA = [
    0.30274731557174117, -0.03855721930558585, 0.023558224385130947, -0.023248389670983735,
    0.0025321922327858535, -0.014782285899037243, 0.0015134192039137442, 0.3213640435618252,
    -0.05097945951782654, -0.004634735512651056, -0.029419760373778636, -0.0008780956421362326,
    -0.019630552348534763, 0.00033902570912678595,
]  # fmt: skip


def test_a_stalled_lsoda_restarts_from_another_first_step_instead_of_falling_back():
    spec = to_run_spec(compose_run(["scenario=task_turn", "basis=fourier3"]))
    p = spec.problem
    res = simulate(p.model, p.basis, np.array(RESTART_LAMBDA), p.x0, n_output=401, sensitivity=False,
                   options=IntegratorOptions(integrator="LSODA", fallback=None))  # fmt: skip
    assert res.success and res.method == "LSODA" and "LSODA stalled 1x; restarted" in res.message


def test_a_failed_run_stores_its_smallest_error_iterate_and_says_so():
    problem, opts = paper_problem("fig3")
    res = plan(problem, PlannerOptions(decay=opts.decay, max_iter=3))
    assert res.status is Status.max_iterations
    assert res.iterate_error == min(it.error_norm for it in res.log)
    assert "Stored: iteration 3" in res.message


def test_a_failure_in_the_secondary_phase_keeps_converged_and_names_the_phase():
    problem, _ = paper_problem("table3_1a_energy")
    res = plan(problem, PlannerOptions(decay=(0.5, 0.01), stop_rule="secondary", secondary_max_iter=3))
    assert res.status is Status.converged and res.final_error < 1e-4
    assert res.secondary_status is Status.max_iterations and "secondary phase ended" in res.message
    first = plan(problem, PlannerOptions(decay=(0.5, 0.01), stop_rule="first"))
    assert first.secondary_status is None


def test_a_run_that_exhausts_its_time_budget_ends_with_its_own_status():
    """A budget of 1 ns has passed before the first iteration starts."""
    problem, _ = paper_problem("table3_1a_energy")
    res = plan(problem, PlannerOptions(decay=(0.5, 0.01), max_run_s=1e-9), n_output=11)
    assert res.status is Status.time_limit and "max_run_s" in res.message and res.iterations == 0


def test_every_fallback_is_logged_and_counted(caplog):
    problem, opts = paper_problem("fig3")
    options = PlannerOptions(decay=opts.decay, max_iter=1, simulation=IntegratorOptions(max_steps=300))
    with caplog.at_level("WARNING", logger="slipplan.planning"):
        res = plan(problem, options, n_output=0)
    assert res.n_fallbacks >= 1 and res.max_simulation_s > 0
    default = IntegratorOptions().integrator
    assert "iteration 0" in caplog.text and default in caplog.text and "fell back to Radau" in caplog.text


def test_a_truncated_run_file_marks_the_run_incomplete(tmp_path):
    spec = to_run_spec(compose_run(["experiment=fig3", "planner.max_iter=1", "n_output=11"]))
    out = write_run(spec, plan(spec.problem, spec.options, n_output=11), tmp_path)
    assert stored_run_is_complete(out)
    data = (out / "trajectory.parquet").read_bytes()
    (out / "trajectory.parquet").write_bytes(data[: len(data) // 2])
    assert not stored_run_is_complete(out)
    (out / "trajectory.parquet").unlink()
    assert not stored_run_is_complete(out)


def test_a_truncated_sweep_index_is_recomputed(tmp_path, monkeypatch):
    import slipplan.app.workflow as wf

    monkeypatch.setattr(wf, "INDEX_DIR", tmp_path)
    wf.sweep_index.cache_clear()
    first = wf.sweep_index("ci")
    (cache,) = tmp_path.glob("ci-*.json")
    cache.write_text(cache.read_text()[:20])
    wf.sweep_index.cache_clear()
    assert wf.sweep_index("ci") == first and json.loads(cache.read_text()) == first
    wf.sweep_index.cache_clear()


@pytest.mark.parametrize("override", ["strict=maybe", "verbose=2x"])
def test_a_switch_that_is_not_true_or_false_is_named_with_its_value(override):
    key, value = override.split("=")
    with pytest.raises(ConfigError, match=f"^{key}: must be true or false, got '{value}'$"):
        validate_jobs([override], multirun=False)
