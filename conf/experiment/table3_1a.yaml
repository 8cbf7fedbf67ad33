# @package _global_
# Table 3, case 1(a) 0S (Fig. 7 without the energy task)
defaults:
  - override /surface: asphalt_dry
  - override /scenario: task_park
  - override /basis: fourier3
  - override /objective: none

experiment: table3_1a
scenario:
  T: 6.0
planner:
  decay: [0.5, 0.01]
  stop_rule: first
