# Table 3 cases 1(a), 2(a): from (0, 0, pi/4) to y_d = (5, 0, pi/2); T = 6 s (1a), 2 s (2a)
name: task_park
start_pose: [0.0, 0.0, 0.7853981633974483]
start_velocity: [0.0, 1.0e-4, 1.0e-4, 0.0, 0.0]
target: [5.0, 0.0, 1.5707963267948966]
T: 6.0
