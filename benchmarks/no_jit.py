"""The same augmented simulation with numba disabled: ``NUMBA_DISABLE_JIT=1 python benchmarks/no_jit.py``.

Prints ``augmented_simulation_nojit_ms: <median of 3>``, the cost numba saves.
"""

import statistics
import time

from slipplan.app.compose import experiment_spec
from slipplan.model.params import SlipModel
from slipplan.simulation.simulate import simulate

fig3 = experiment_spec("fig3").problem
basis, lam = fig3.basis, fig3.lambda0
times = []
for _ in range(3):
    t = time.perf_counter()
    simulate(SlipModel(), basis, lam, fig3.x0)
    times.append(time.perf_counter() - t)
print(f"augmented_simulation_nojit_ms: {1e3 * statistics.median(times):.4g}")
