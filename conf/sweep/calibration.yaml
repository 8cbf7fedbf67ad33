# @package _global_
# The four rows of Table 3 without a secondary task over the values the paper leaves open,
# within its stated ranges: k_s in [0.9, 0.95], Eq. 5's c4 in {0, 0.02, 0.04} s/m, each friction tail.
# 4 x 6 x 3 x 3 = 216 runs: `snakemake --cores 2 calibration`, or `slipplan -m +sweep=calibration`.
hydra:
  sweeper:
    params:
      experiment: table3_1a,table3_1b,table3_2a,table3_2b
      model.lateral_attenuation: 0.9,0.91,0.92,0.93,0.94,0.95
      model.c4: 0.0,0.02,0.04
      model.friction_tail: saturate,zero,literal
