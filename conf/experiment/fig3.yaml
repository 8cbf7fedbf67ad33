# @package _global_
# Fig. 3: dry asphalt
defaults:
  - override /surface: asphalt_dry
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: none

experiment: fig3
planner:
  decay: [0.5, 0.0]
  stop_rule: first
