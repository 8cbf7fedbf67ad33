# Table 3 cases 1(b), 2(b): from (0, 0, pi/4) to y_d = (5, 3, 0); T = 5 s (1b), 2 s (2b)
name: task_turn
start_pose: [0.0, 0.0, 0.7853981633974483]
start_velocity: [0.0, 1.0e-4, 1.0e-4, 0.0, 0.0]
target: [5.0, 3.0, 0.0]
T: 5.0
