"""The demonstrator's hand: a kinematic (mocap) body moved by tool-centre-point displacements.

No joints: the hand follows its targets exactly (interpolated within the control step) and
pushes the objects it touches; a closed hand holds an object through the same weld as the
gripper. Human-like timing (smooth, faster or slower than the robot) is shaped by the caller
(``sim.handdemo``).
"""
from __future__ import annotations

import numpy as np

from sim import CHUNKS


class Hand:
    def __init__(self, world):
        m = world.model
        self.w = world
        self.mocap = int(m.body_mocapid[m.body("hand").id])
        self.tcp_offset = m.site_pos[m.site("tcp").id].copy()  # hand frame = world frame (no rotation)

    def reset(self, tcp: np.ndarray) -> None:
        self.w.data.mocap_pos[self.mocap] = tcp - self.tcp_offset

    def act(self, delta: np.ndarray, close: bool) -> None:
        d = self.w.data
        start = d.mocap_pos[self.mocap].copy()
        goal = start + delta
        goal[2] = max(goal[2], 0.012 - self.tcp_offset[2])  # the fingertips stay above the table
        for k in range(CHUNKS):
            d.mocap_pos[self.mocap] = start + (goal - start) * (k + 1) / CHUNKS
            self.w.run_chunk()
