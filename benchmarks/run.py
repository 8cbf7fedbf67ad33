"""Benchmarks of slipplan (``make bench``): medians of repeated runs on this machine.

Prints one ``name: value`` line per figure, e.g. ``augmented_simulation_ms: 12.3``,
and writes them to benchmarks/results.json.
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

from slipplan.config import to_run_spec
from slipplan.paper import PAPER_RUNS, planning_problem
from slipplan.planner import plan
from slipplan.simulate import IntegratorOptions, simulate
from slipplan.workflow import compose_run

REPEATS = int(os.environ.get("SLIPPLAN_BENCH_REPEATS", "7"))


paper_problem = planning_problem


def median_time(fn, repeats=REPEATS) -> float:
    fn()  # warm-up: JIT compilation or cache load
    times = []
    for _ in range(repeats):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def cold_process_s(cache_dir: str | None) -> float:
    """Wall time of a new process that imports slipplan and runs one augmented simulation."""
    code = (
        "import numpy as np;from slipplan.basis import FourierBasis;from slipplan.model import SlipModel;"
        "from slipplan.simulate import simulate;from slipplan.paper import PAPER_RUNS;r=PAPER_RUNS['fig3'];"
        "b=FourierBasis(r.order,r.horizon);simulate(SlipModel(),b,b.repeat(r.lambda0_per_wheel),np.array(r.x0))"
    )
    env = dict(os.environ)
    if cache_dir is not None:
        env["NUMBA_CACHE_DIR"] = cache_dir
    t = time.perf_counter()
    subprocess.run([sys.executable, "-c", code], check=True, env=env)
    return time.perf_counter() - t


def with_integrator(options, method: str):
    return dataclasses.replace(options, integrator=dataclasses.replace(options.integrator, method=method))


def main() -> None:
    results: dict[str, float] = {}
    problem, opts = paper_problem("fig3")
    lam0 = problem.lambda0
    for suffix, method in (("", "BDF"), ("_lsoda", "LSODA")):  # the default (compiled loop), then LSODA
        integrator = IntegratorOptions(method=method)
        results[f"augmented_simulation{suffix}_ms"] = 1e3 * median_time(
            lambda integrator=integrator: simulate(
                problem.model, problem.basis, lam0, problem.x0, options=integrator
            )
        )
        results[f"state_only_simulation{suffix}_ms"] = 1e3 * median_time(
            lambda integrator=integrator: simulate(
                problem.model, problem.basis, lam0, problem.x0, sensitivity=False, options=integrator
            )
        )
        fig3 = with_integrator(opts, method)
        results[f"planning_fig3{suffix}_s"] = median_time(
            lambda fig3=fig3: plan(problem, fig3), repeats=max(3, REPEATS // 2)
        )
    results["speedup_augmented_simulation"] = (
        results["augmented_simulation_lsoda_ms"] / results["augmented_simulation_ms"]
    )
    results["speedup_planning_fig3"] = results["planning_fig3_lsoda_s"] / results["planning_fig3_s"]
    ice = to_run_spec(
        compose_run(["surface=ice", "scenario=task_park", "basis=fourier3", "planner.method=robust"])
    )
    results["planning_ice_robust_s"] = median_time(lambda: plan(ice.problem, ice.options), repeats=5)
    optimal = to_run_spec(compose_run(["experiment=table3_1a_energy", "planner.method=optimal"]))
    results["planning_optimal_1a_s"] = median_time(lambda: plan(optimal.problem, optimal.options), repeats=3)
    problems = [paper_problem(n) for n in PAPER_RUNS]
    results["paper_runs_total_s"] = median_time(lambda: [plan(p, o) for p, o in problems], repeats=3)
    problems_lsoda = [(p, with_integrator(o, "LSODA")) for p, o in problems]
    results["paper_runs_total_lsoda_s"] = median_time(
        lambda: [plan(p, o) for p, o in problems_lsoda], repeats=3
    )
    results["cold_process_cached_s"] = statistics.median(cold_process_s(None) for _ in range(3))
    with tempfile.TemporaryDirectory() as empty:
        results["cold_process_uncached_s"] = cold_process_s(empty)
    for key, value in results.items():
        print(f"{key}: {value:.4g}")
    out = Path(__file__).with_name("results.json")
    out.write_text(json.dumps(results, indent=2) + "\n")


if __name__ == "__main__":
    main()
