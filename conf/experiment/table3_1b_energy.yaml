# @package _global_
# Table 3, case 1(b) 0S+1S_en (Fig. 8); the secondary stop rule reproduces the paper's energy drop
defaults:
  - override /surface: asphalt_dry
  - override /scenario: task_turn
  - override /basis: fourier3
  - override /objective: energy

experiment: table3_1b_energy
scenario:
  T: 5.0
planner:
  decay: [0.5, 0.1]
  stop_rule: secondary
