"""The MuJoCo kitchen world: play data, hand demonstrations, evaluation (see docs/sim.md).

Action space (``ACTION_NAMES``, 5 Hz): the tool centre point's displacement in the world frame
over the next control step, in metres (each axis clipped to +-``MAX_DELTA_M``), and a gripper
command in [-1, 1] (> 0 closes the gripper, <= 0 opens it). The gripper always points down.

Importing this package is cheap (no mujoco); ``sim.world`` sets ``MUJOCO_GL=egl`` before mujoco.
"""
from __future__ import annotations

ACTION_NAMES = ("dx_m", "dy_m", "dz_m", "gripper")
ACTION_DIM = len(ACTION_NAMES)
MAX_DELTA_M = 0.04  # per axis and control step (0.2 m/s)
CONTROL_HZ = 5.0
PHYSICS_DT_S = 0.004
SUBSTEPS = int(round(1.0 / CONTROL_HZ / PHYSICS_DT_S))  # 50 physics steps per control step
CHUNKS = 5  # control-step interpolation chunks (smooth motion, success checked after each)
JOINT_NAMES = ("waist", "shoulder", "elbow", "forearm_roll", "wrist_angle", "wrist_rotate",
               "finger_left", "finger_right")
