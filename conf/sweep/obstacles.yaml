# @package _global_
# Obstacles beyond the paper: Fig. 3's problem (obstacle_park) on 3 surfaces x 2 placements of discs
# x 3 methods = 18 runs: `slipplan -m +sweep=obstacles`, or `snakemake --cores 2 --config
# study_sweep=obstacles -- study`; `slipplan-aggregate obstacles` tells per method how often the
# target and the margin were both met (docs/planner.md).
defaults:
  - override /experiment: obstacle_park

hydra:
  sweeper:
    params:
      surface: asphalt_dry,asphalt_wet,cobblestones_wet
      scenario.obstacles: "[[2.5,-0.6,0.3]],[[0.9,0.5,0.2],[3.8,-1.0,0.25]]"
      planner.method: ecsa,robust,optimal
