"""Benchmarks of slipplan (``make bench``): medians of repeated runs on this machine.

Prints one ``name: value`` line per figure, e.g. ``augmented_simulation_ms: 12.3``,
and writes them to benchmarks/results.json; ``make bench`` then stores them in docs/measured.json
(scripts/measured.py), the source of docs/performance.md's table.
"""

from __future__ import annotations

import dataclasses
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from slipplan.app.compose import compose_run, experiment_spec
from slipplan.app.config import to_run_spec
from slipplan.app.workflow import sweep_experiments
from slipplan.planning import plan
from slipplan.simulation.simulate import IntegratorOptions, simulate

REPEATS = int(os.environ.get("SLIPPLAN_BENCH_REPEATS", "7"))


def paper_problem(name: str):
    """The paper's run ``name`` under the paper's stop rule 'first' (the energy presets use 'secondary')."""
    spec = experiment_spec(name, "planner.stop_rule=first")
    return spec.problem, spec.options


def median_time(fn, repeats=REPEATS) -> float:
    fn()  # warm-up: JIT compilation or cache load
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def paired_median_times(new, old, repeats=REPEATS) -> tuple[float, float, float]:
    """Medians of ``new`` and ``old`` timed in alternation, and the median of the per-pair ratios old/new.

    The two see the same machine state in each pair, so their ratio is robust to drifts in load.
    """
    new(), old()
    pairs = []
    for _ in range(repeats):
        t = time.perf_counter()
        new()
        t_new = time.perf_counter() - t
        t = time.perf_counter()
        old()
        pairs.append((t_new, time.perf_counter() - t))
    t_new, t_old = zip(*pairs, strict=True)
    return statistics.median(t_new), statistics.median(t_old), statistics.median(o / n for n, o in pairs)


def cold_process_s(cache_dir: str | None) -> float:
    """Wall time of a new process that imports slipplan and runs one augmented simulation."""
    code = (
        "import numpy as np;from slipplan.model.basis import FourierBasis;from slipplan.model.params import "
        "SlipModel;from slipplan.simulation.simulate import simulate;b=FourierBasis(2,4.0);"
        "simulate(SlipModel(),b,b.repeat([0.5,0.01,0.01,0.001,0.001]),np.array([0,0,0.163*np.pi/2,0,0,0,1e-6,1e-6,0,0]))"
    )
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
    return time.perf_counter() - t


def study_overhead(chunks: int = 24) -> dict[str, float]:
    """Per run of the study: its share of composing the sweep, validating it, and storing it (chunk 0).

    Planning is not counted: the chunk's runs are planned once, untimed, and stored (write_chunk) in a
    temporary directory; validation is the median of a run's spec_of from the index's config, as a job
    reads it.
    """
    from slipplan.app.compose import compose_runs
    from slipplan.app.config import run_config, spec_of
    from slipplan.app.store import provenance, write_chunk
    from slipplan.app.workflow import sweep_overrides

    runs = sweep_overrides("study")
    start = time.perf_counter()
    configs = [run_config(cfg) for cfg in compose_runs(runs)]
    compose_ms = 1e3 * (time.perf_counter() - start) / len(runs)
    chunk = configs[0::chunks]
    validate = []
    for config in chunk:
        t = time.perf_counter()
        spec_of(config)
        validate.append(1e3 * (time.perf_counter() - t))
    specs = [spec_of(c) for c in chunk]
    planned = [(spec, plan(spec.problem, spec.options, n_output=spec.n_output)) for spec in specs]
    with tempfile.TemporaryDirectory() as out:
        t = time.perf_counter()
        write_chunk(planned, Path(out), provenance({"sweep": "study"}))
        store_ms = 1e3 * (time.perf_counter() - t) / len(planned)
    validate_ms = statistics.median(validate)
    return {
        "study_compose_per_run_ms": compose_ms,
        "study_validate_per_run_ms": validate_ms,
        "study_store_per_run_ms": store_ms,
        "study_overhead_per_run_ms": compose_ms + validate_ms + store_ms,
    }


def new_process_s(args: list[str]) -> float:
    """Wall time of a new ``slipplan`` process with ``args`` (a config error, --help)."""
    t = time.perf_counter()
    subprocess.run([str(Path(sys.executable).with_name("slipplan")), *args], capture_output=True, check=False)
    return time.perf_counter() - t


def no_jit_ms() -> float:
    """benchmarks/no_jit.py's augmented simulation with numba disabled, in a new process."""
    script = Path(__file__).with_name("no_jit.py")
    env = dict(os.environ, NUMBA_DISABLE_JIT="1")
    out = subprocess.run([sys.executable, str(script)], check=True, env=env, capture_output=True, text=True)
    return float(out.stdout.split(":")[-1])


def long_horizon_figures() -> dict[str, float]:
    """Fig. 3's lambda0 over T = 1000 s with sensitivities, BDF and LSODA timed in alternation."""
    problem = experiment_spec("fig3", "scenario.T=1000").problem

    def run(method):
        options = IntegratorOptions(integrator=method)
        return lambda: simulate(problem.model, problem.basis, problem.lambda0, problem.x0, options=options)

    new, old, _ = paired_median_times(run("BDF"), run("LSODA"), repeats=3)
    return {"long_horizon_simulation_s": new, "long_horizon_simulation_lsoda_s": old}


def with_integrator(options, method: str):
    return dataclasses.replace(options, simulation=dataclasses.replace(options.simulation, integrator=method))


def tracking_figures() -> dict[str, float]:
    """NMPC's p95 wall time per sample (Fig. 3's plan on snow, default Ts and budget), Ts, TV-LQR gains."""
    import numpy as np

    from slipplan.model.surfaces import SURFACES
    from slipplan.tracking.controllers import adaptive_nmpc, learning, nmpc, tvlqr
    from slipplan.tracking.loop import closed_loop
    from slipplan.tracking.options import TrackingOptions
    from slipplan.tracking.reference import sample_plan
    from slipplan.tracking.truth import Mismatch, true_model

    problem, options = paper_problem("fig3")
    tracking = TrackingOptions()
    reference = sample_plan(problem, plan(problem, options, n_output=0).lam, tracking.sample_period)
    snow = true_model(problem.model, Mismatch(surface="snow"))
    closed_loop(reference, nmpc.Controller(reference), snow, tracking)  # warm-up

    def p95_ms(module) -> float:
        runs = [closed_loop(reference, module.Controller(reference, module.Settings()), snow, tracking)
                for _ in range(REPEATS)]  # fmt: skip
        return float(np.percentile(np.concatenate([run.compute_s for run in runs]), 95) * 1e3)

    replans = []  # every re-plan of the learning controller, Fig. 3's plan on each Table 2 surface
    for surface in SURFACES:
        controller = learning.Controller(reference)
        closed_loop(reference, controller, true_model(problem.model, Mismatch(surface=surface)), tracking)
        replans += [r.wall_s for r in controller.replans if r.status != "kept"]
    return {
        "learning_step_ms_p95": p95_ms(learning),
        "replan_s_p95": float(np.percentile(replans, 95)),
        "replan_delay_ms": learning.Settings().replan_delay * tracking.sample_period * 1e3,
        "nmpc_step_ms_p95": p95_ms(nmpc),
        "adaptive_nmpc_step_ms_p95": p95_ms(adaptive_nmpc),
        "tracking_sample_period_ms": tracking.sample_period * 1e3,
        "tvlqr_gains_s": median_time(lambda: tvlqr.Controller(reference)),
    }


def mujoco_figures() -> dict[str, float]:
    """One 50 ms held interval of the MuJoCo plant (Fig. 3's first held torque, from its start) and the
    real-time factor of the default controller's closed loop of Fig. 3's plan in MuJoCo (T / wall time)."""
    from slipplan.tracking.controllers import learning
    from slipplan.tracking.loop import closed_loop
    from slipplan.tracking.mujoco.plant import MujocoPlant
    from slipplan.tracking.options import TrackingOptions
    from slipplan.tracking.reference import sample_plan

    problem, options = paper_problem("fig3")
    tracking = TrackingOptions()
    reference = sample_plan(problem, plan(problem, options, n_output=0).lam, tracking.sample_period)
    plant = MujocoPlant(problem.model)

    def interval() -> None:
        plant.start(problem.x0)
        plant.step(reference.u[0], tracking.sample_period)

    loop_s = median_time(lambda: closed_loop(reference, learning.Controller(reference), plant, tracking), 3)
    return {
        "mujoco_interval_ms": 1e3 * median_time(interval),
        "speedup_mujoco_real_time": problem.basis.horizon / loop_s,
    }


def main() -> None:
    results: dict[str, float] = {}
    problem, opts = paper_problem("fig3")
    lam0 = problem.lambda0
    bdf, lsoda = (
        IntegratorOptions(integrator="BDF"),
        IntegratorOptions(integrator="LSODA"),
    )  # the default, and LSODA

    def simulation(options, sensitivity=True):
        return lambda: simulate(
            problem.model, problem.basis, lam0, problem.x0, sensitivity=sensitivity, options=options
        )

    new, old, ratio = paired_median_times(simulation(bdf), simulation(lsoda))
    results |= {"augmented_simulation_ms": 1e3 * new, "augmented_simulation_lsoda_ms": 1e3 * old}
    results["speedup_augmented_simulation"] = ratio
    results["augmented_simulation_nojit_ms"] = no_jit_ms()
    new, old, _ = paired_median_times(simulation(bdf, False), simulation(lsoda, False))
    results |= {"state_only_simulation_ms": 1e3 * new, "state_only_simulation_lsoda_ms": 1e3 * old}
    results |= long_horizon_figures()
    fig3_bdf, fig3_lsoda = with_integrator(opts, "BDF"), with_integrator(opts, "LSODA")
    new, old, ratio = paired_median_times(lambda: plan(problem, fig3_bdf), lambda: plan(problem, fig3_lsoda))
    results |= {"planning_fig3_s": new, "planning_fig3_lsoda_s": old, "speedup_planning_fig3": ratio}
    park = experiment_spec("obstacle_park", "planner.method=robust")
    results["planning_obstacle_park_s"] = median_time(lambda: plan(park.problem, park.options), repeats=5)
    ice = to_run_spec(
        compose_run(["surface=ice", "scenario=task_park", "basis=fourier3", "planner.method=robust"])
    )
    results["planning_ice_robust_s"] = median_time(lambda: plan(ice.problem, ice.options), repeats=5)
    optimal = to_run_spec(compose_run(["experiment=table3_1a_energy", "planner.method=optimal"]))
    results["planning_optimal_1a_s"] = median_time(lambda: plan(optimal.problem, optimal.options), repeats=3)
    problems = [paper_problem(n) for n in sweep_experiments("paper")]
    results["paper_runs_total_s"] = median_time(lambda: [plan(p, o) for p, o in problems], repeats=3)
    problems_lsoda = [(p, with_integrator(o, "LSODA")) for p, o in problems]
    results["paper_runs_total_lsoda_s"] = median_time(
        lambda: [plan(p, o) for p, o in problems_lsoda], repeats=3
    )
    results |= study_overhead()
    results |= tracking_figures()
    results |= mujoco_figures()
    results["cli_error_s"] = statistics.median(new_process_s(["surfce=snow"]) for _ in range(3))
    results["cli_help_s"] = statistics.median(new_process_s(["--help"]) for _ in range(3))
    results["cold_process_cached_s"] = statistics.median(cold_process_s(None) for _ in range(3))
    with tempfile.TemporaryDirectory() as empty:
        results["cold_process_uncached_s"] = cold_process_s(empty)
    for key, value in results.items():
        print(f"{key}: {value:.4g}")
    out = Path(__file__).with_name("results.json")
    out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
