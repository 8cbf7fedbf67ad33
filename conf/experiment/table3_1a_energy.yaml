# @package _global_
# Table 3, case 1(a) 0S+1S_en (Fig. 7); the secondary stop rule reproduces the paper's energy drop
defaults:
  - override /surface: asphalt_dry
  - override /scenario: task_park
  - override /basis: fourier3
  - override /objective: energy

experiment: table3_1a_energy
scenario:
  T: 6.0
planner:
  decay: [0.5, 0.01]
  stop_rule: secondary
