# Figs. 3-6: from (0, 0, pi/2) at near rest to y_d = (5, 0, pi/2) in T = 4 s
name: fig_park
start_pose: [0.0, 0.0, 1.5707963267948966]
start_velocity: [0.0, 1.0e-6, 1.0e-6, 0.0, 0.0]
target: [5.0, 0.0, 1.5707963267948966]
T: 4.0
