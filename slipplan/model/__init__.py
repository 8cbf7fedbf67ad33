"""The model: robot, surfaces (Table 2), slip model parameters, slip forces, dynamics, control basis.

Pure data and compiled kernels; nothing here knows files, configs or plots.
"""
