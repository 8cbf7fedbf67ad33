"""The paper's published numbers, in one place (the runs themselves are the configs of conf/experiment/).

Used by the tests, the Table 3 comparison and the calibration.
"""

from __future__ import annotations

#: Table 3 as printed, the exponents' lost minus signs restored (docs/model.md):
#: (1/2 int u^T u, int |A w_dot|^2, int v^T v, int v_dot^T v_dot) of each run, keyed by its experiment.
TABLE3: dict[str, tuple[float, float, float, float]] = {
    "table3_1a": (0.42, 9.05e-4, 10.39, 13.06),
    "table3_1a_energy": (0.22, 2.66e-4, 7.46, 7.61),
    "table3_1b": (0.51, 1.70e-4, 10.30, 2.76),
    "table3_1b_energy": (0.32, 5.17e-4, 8.60, 1.74),
    "table3_2a": (5.30, 5.19, 17.36, 42.89),
    "table3_2a_slip": (5.24, 4.79, 17.49, 43.15),
    "table3_2b": (6.29, 3.17e-2, 23.56, 31.49),
    "table3_2b_slip": (6.17, 2.76e-2, 23.93, 31.93),
}
