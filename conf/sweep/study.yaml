# @package _global_
# A study beyond the paper: 7 surfaces x 2 scenarios x 3 objectives x 3 orders x 2 decay pairs
# x 2 planner methods (ecsa, robust) = 504 runs.
# `slipplan -m +sweep=study`, or `snakemake --cores 2 study`.
defaults:
  - override /basis: fourier3

planner:
  max_iter: 100

hydra:
  sweeper:
    params:
      surface: asphalt_dry,asphalt_wet,concrete_dry,cobblestones_dry,cobblestones_wet,snow,ice
      scenario: task_park,task_turn
      objective: none,energy,slip
      basis.order: 2,3,4
      planner.decay: '[0.5,0.1],[0.8,0.1]'
      planner.method: ecsa,robust
