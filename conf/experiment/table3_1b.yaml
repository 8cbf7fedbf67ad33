# @package _global_
# Table 3, case 1(b) 0S (Fig. 8 without the energy task)
defaults:
  - override /surface: asphalt_dry
  - override /scenario: task_turn
  - override /basis: fourier3
  - override /objective: none

experiment: table3_1b
scenario:
  T: 5.0
planner:
  decay: [0.5, 0.1]
  stop_rule: first
