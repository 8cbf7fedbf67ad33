# @package _global_
# Fig. 4: wet asphalt
defaults:
  - override /surface: asphalt_wet
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: none

experiment: fig4
planner:
  decay: [0.5, 0.0]
  stop_rule: first
