"""The smallest peak torque with which a paper plan's basis still meets its target (docs/planner.md).

    python scripts/min_peak_torque.py fig3 [--starts 6] [--nodes 400]

SLSQP minimises t over (lambda, t) subject to y(T) = y_d (the end-point map and its Jacobian from the
variational equation) and -t <= u_i(t_j) <= t at ``--nodes`` uniform times, from the paper plan and
``--starts - 1`` starts perturbed by 30 % (numpy's default_rng(1)); it prints each start's peak.
"""

from __future__ import annotations

import argparse

import numpy as np
from scipy.optimize import minimize

from slipplan.app.compose import experiment_spec
from slipplan.model.dynamics import output, output_matrix
from slipplan.planning import plan
from slipplan.simulation.simulate import simulate


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("experiment")
    ap.add_argument("--starts", type=int, default=6)
    ap.add_argument("--nodes", type=int, default=400)
    args = ap.parse_args()
    spec = experiment_spec(args.experiment)
    problem, basis = spec.problem, spec.problem.basis
    p, n = problem.model.pack(), basis.n_params
    rows = basis.rows(np.linspace(0.0, basis.horizon, args.nodes))
    m, k = rows.shape[0], basis.n_per_input
    bound_rows = np.zeros((4 * m, n + 1))
    bound_rows[:, n] = 1.0
    for i, block in enumerate((-rows, rows)):
        bound_rows[i * m : (i + 1) * m, :k] = block
        bound_rows[(2 + i) * m : (3 + i) * m, k : 2 * k] = block
    cache: dict = {}

    def end(z):
        key = z[:n].tobytes()
        if key not in cache:
            sim = simulate(problem.model, basis, z[:n], problem.x0, options=spec.options.simulation)
            cache[key] = (output(sim.x[-1], p) - problem.target, output_matrix(p) @ sim.jacobian)
        return cache[key]

    constraints = [
        {"type": "eq", "fun": lambda z: end(z)[0], "jac": lambda z: np.hstack([end(z)[1], np.zeros((3, 1))])},
        {"type": "ineq", "fun": lambda z: bound_rows @ z, "jac": lambda z: bound_rows},
    ]
    planned = plan(problem, spec.options, n_output=0).lam
    rng = np.random.default_rng(1)
    for start in range(args.starts):
        lam0 = planned * (1 + (0.3 * rng.normal(size=n) if start else 0))
        z0 = np.append(lam0, np.abs(basis.controls(np.linspace(0, basis.horizon, m), lam0)).max())
        res = minimize(lambda z: z[n], z0, jac=lambda z: np.eye(n + 1)[n], constraints=constraints,
                       method="SLSQP", options={"maxiter": 300})  # fmt: skip
        miss = float(np.linalg.norm(end(res.x)[0]))
        print(f"start {start}: peak {res.x[n]:.4f} N m, |y(T) - y_d| = {miss:.2g} ({res.message})")


if __name__ == "__main__":
    main()
