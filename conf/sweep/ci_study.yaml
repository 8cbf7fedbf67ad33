# @package _global_
# A four-run study for the tests: `snakemake --config study_sweep=ci_study study_chunks=2 -- study`
n_output: 51
planner:
  max_iter: 40
hydra:
  sweeper:
    params:
      surface: asphalt_dry,snow
      basis.order: 2,3
