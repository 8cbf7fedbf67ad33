# @package _global_
# The four task-priority runs under both stopping rules (Table 3's gap to the optimum compares both):
# `slipplan -m +sweep=stop_rules`. Four of the eight are the paper's own presets.
hydra:
  sweeper:
    params:
      experiment: table3_1a_energy,table3_1b_energy,table3_2a_slip,table3_2b_slip
      planner.stop_rule: first,secondary
