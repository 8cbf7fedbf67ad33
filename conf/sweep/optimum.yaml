# @package _global_
# The optimum in the same basis for each task-priority run (planner.method=optimal):
# `slipplan -m +sweep=optimum`.
hydra:
  sweeper:
    params:
      experiment: table3_1a_energy,table3_1b_energy,table3_2a_slip,table3_2b_slip
      planner.method: optimal
