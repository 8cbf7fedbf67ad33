# @package _global_
# Fig. 4's problem (wet asphalt, (0, 0, pi/2) to (5, 0, pi/2) in T = 4 s) with two discs that
# Fig. 4's plan crosses, one on each of its bends: the obstacle task keeps 5 cm off both.
defaults:
  - override /surface: asphalt_wet
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: obstacles

experiment: obstacle_wet
scenario:
  obstacles: [[0.9, 0.5, 0.2], [3.8, -1.0, 0.25]]
objective:
  margin: 0.05
planner:
  decay: [0.5, null]
  # robust's steps at most 0.3 |lambda| (the default 1.0): from lambda0 a full step carries the path
  # into a wide detour that slips (energy 5.5 against 1.1) and takes three times the iterations
  trust_radius: 0.3
  stop_rule: first
