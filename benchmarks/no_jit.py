"""The same augmented simulation with numba disabled: ``NUMBA_DISABLE_JIT=1 python benchmarks/no_jit.py``.

Prints ``augmented_simulation_nojit_ms: <median of 3>``, the cost numba saves.
"""

import statistics
import time

import numpy as np

from slipplan.analysis.paper import PAPER_RUNS
from slipplan.model.basis import FourierBasis
from slipplan.model.params import SlipModel
from slipplan.simulation.simulate import simulate

run = PAPER_RUNS["fig3"]
basis = FourierBasis(run.order, run.horizon)
lam = basis.repeat(run.lambda0_per_wheel)
times = []
for _ in range(3):
    t = time.perf_counter()
    simulate(SlipModel(), basis, lam, np.array(run.x0))
    times.append(time.perf_counter() - t)
print(f"augmented_simulation_nojit_ms: {1e3 * statistics.median(times):.4g}")
