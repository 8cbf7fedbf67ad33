# @package _global_
# Table 3, case 2(a) 0S+1S_slip (Fig. 9); the paper's literal stop rule
defaults:
  - override /surface: asphalt_wet
  - override /scenario: task_park
  - override /basis: fourier3
  - override /objective: slip

experiment: table3_2a_slip
scenario:
  T: 2.0
planner:
  decay: [0.5, 2.5]
  stop_rule: first
