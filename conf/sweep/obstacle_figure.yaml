# @package _global_
# obstacle_park by each method: the runs paper_figures/obstacles.png draws beside Fig. 3's plan
# (`snakemake --cores 2` makes them; `slipplan -m +sweep=obstacle_figure` by hand)
defaults:
  - override /experiment: obstacle_park

hydra:
  sweeper:
    params:
      planner.method: ecsa,robust,optimal
