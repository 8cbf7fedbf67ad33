# @package _global_
# Table 3, case 2(a) 0S (Fig. 9 without the slip task)
defaults:
  - override /surface: asphalt_wet
  - override /scenario: task_park
  - override /basis: fourier3
  - override /objective: none

experiment: table3_2a
scenario:
  T: 2.0
planner:
  decay: [0.5, 2.5]
  stop_rule: first
