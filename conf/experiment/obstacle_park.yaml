# @package _global_
# Fig. 3's problem (dry asphalt, (0, 0, pi/2) to (5, 0, pi/2) in T = 4 s) with a disc that Fig. 3's
# plan crosses (its clearance reaches -0.28 m): the obstacle task keeps 5 cm off it.
defaults:
  - override /surface: asphalt_dry
  - override /scenario: fig_park
  - override /basis: fourier2
  - override /objective: obstacles

experiment: obstacle_park
scenario:
  obstacles: [[2.5, -0.6, 0.3]]
objective:
  margin: 0.05
planner:
  decay: [0.5, null]
  # robust's steps at most 0.3 |lambda| (the default 1.0): from lambda0 a full step carries the path
  # into a wide detour that slips (energy 5.5 against 1.1) and takes three times the iterations
  trust_radius: 0.3
  stop_rule: first
