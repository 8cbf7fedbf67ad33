"""Analysis of stored results: the paper's values, Table 3, calibration and open-loop robustness."""
