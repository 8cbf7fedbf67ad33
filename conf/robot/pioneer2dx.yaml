# Pioneer 2DX, Sect. 4 of the paper
name: pioneer2dx
half_axle: 0.163     # l [m]
wheel_radius: 0.0825 # r [m]
mass: 8.67           # m [kg]
inertia: 0.256       # I [kg m^2]
wheel_inertia: 0.02  # I_w [kg m^2]
