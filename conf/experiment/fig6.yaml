# @package _global_
# Fig. 6: snow
defaults:
  - override /surface: snow
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: none

experiment: fig6
planner:
  decay: [0.5, 0.0]
  stop_rule: first
