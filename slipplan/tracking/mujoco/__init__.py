"""The Pioneer 2DX in MuJoCo: the second physics of a closed loop (``truth.plant=mujoco``).

:mod:`~slipplan.tracking.mujoco.options` (the ``truth.mujoco.*`` settings),
:mod:`~slipplan.tracking.mujoco.mjcf` (the MJCF model written from the robot config),
:mod:`~slipplan.tracking.mujoco.state` (MuJoCo's qpos, qvel <-> slipplan's x) and
:mod:`~slipplan.tracking.mujoco.plant` (the plant; the only module that imports ``mujoco``).
"""
