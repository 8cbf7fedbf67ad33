# @package _global_
# Table 3, case 2(b) 0S+1S_slip (Fig. 10); the paper's literal stop rule
defaults:
  - override /surface: asphalt_wet
  - override /scenario: task_turn
  - override /basis: fourier3
  - override /objective: slip

experiment: table3_2b_slip
scenario:
  T: 2.0
planner:
  decay: [0.5, 2.5]
  stop_rule: first
basis:
  lambda0_head: [1.5, 0.01, 0.01]
