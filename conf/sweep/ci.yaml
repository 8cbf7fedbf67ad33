# @package _global_
# A two-run workflow for the tests: `snakemake --config sweep=ci -- paper_figures/fig10.png results/summary.parquet`
n_output: 101
hydra:
  sweeper:
    params:
      experiment: table3_2b,table3_2b_slip
