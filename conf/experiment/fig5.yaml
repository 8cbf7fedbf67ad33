# @package _global_
# Fig. 5: wet cobblestones
defaults:
  - override /surface: cobblestones_wet
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: none

experiment: fig5
planner:
  decay: [0.5, 0.0]
  stop_rule: first
