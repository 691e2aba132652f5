"""The arm: closed-form inverse kinematics for a down-pointing gripper, and position control.

The gripper always points straight down with ``forearm_roll = 0``, so the arm works in the
vertical plane set by the waist and the tool centre point fixes every joint: waist =
atan2(-x, y); shoulder/elbow solve the two-link triangle to the wrist (elbow up); wrist_angle
makes the gripper vertical; wrist_rotate = waist - pi/2 keeps the fingers closing along world y
(a flat face for pushing along x; objects to grasp lie along x). Each control step interpolates the joint targets over
``CHUNKS`` pieces, so the joints move smoothly and stop only when the action is zero.
"""
from __future__ import annotations

import numpy as np

from sim import CHUNKS, JOINT_NAMES
from sim import layout as L

REACH_M = L.UPPER_ARM_M + L.FOREARM_M - 0.005
FINGER_OPEN_M, FINGER_CLOSED_M = 0.03, 0.0
TCP_MIN_Z_M = 0.008
TCP_MIN_R_M = 0.12  # keep out of the base


def ik(target: np.ndarray) -> np.ndarray:
    """(3,) tool-centre-point position, m -> (6,) arm joint angles, rad (order of JOINT_NAMES[:6])."""
    x, y, z = target
    r = np.hypot(x, y)
    waist = np.arctan2(-x, y)
    dx, dz = r, z + L.WRIST_TO_TCP_M - L.SHOULDER_Z_M  # shoulder -> wrist in the arm plane
    dist = np.hypot(dx, dz)
    if dist > REACH_M:  # out of reach: stretch towards it
        dx, dz, dist = dx * REACH_M / dist, dz * REACH_M / dist, REACH_M
    l1, l2 = L.UPPER_ARM_M, L.FOREARM_M
    cos_b = np.clip((l1 * l1 + dist * dist - l2 * l2) / (2 * l1 * dist), -1.0, 1.0)
    a1 = np.arctan2(dz, dx) + np.arccos(cos_b)  # upper-arm angle above horizontal (elbow up)
    a2 = np.arctan2(dz - l1 * np.sin(a1), dx - l1 * np.cos(a1))  # forearm angle
    shoulder = a1 - np.pi / 2
    elbow = a2 - shoulder
    wrist = -np.pi / 2 - a2
    return np.array([waist, shoulder, elbow, 0.0, wrist, waist - np.pi / 2])


def clamp_workspace(p: np.ndarray) -> np.ndarray:
    p = p.copy()
    p[2] = max(p[2], TCP_MIN_Z_M)
    r = np.hypot(p[0], p[1])
    if r < TCP_MIN_R_M:
        p[:2] *= TCP_MIN_R_M / max(r, 1e-9)
    return p


class Arm:
    def __init__(self, world):
        m = world.model
        self.w = world
        self.qadr = np.array([m.joint(j).qposadr[0] for j in JOINT_NAMES])
        self.dadr = np.array([m.joint(j).dofadr[0] for j in JOINT_NAMES])
        self.q_cmd = np.zeros(6)

    def reset(self, tcp: np.ndarray) -> None:
        d = self.w.data
        self.q_cmd = ik(clamp_workspace(tcp))
        d.qpos[self.qadr[:6]] = self.q_cmd
        d.qpos[self.qadr[6:]] = FINGER_OPEN_M
        d.ctrl[:6], d.ctrl[6:8] = self.q_cmd, FINGER_OPEN_M

    def act(self, delta: np.ndarray, close: bool) -> None:
        d = self.w.data
        # a zero action holds the last command (an arm pressing on something keeps pressing, still)
        q_new = self.q_cmd if not np.any(delta) else ik(clamp_workspace(self.w.tcp() + delta))
        q_old = self.q_cmd
        d.ctrl[6:8] = FINGER_CLOSED_M if close else FINGER_OPEN_M
        for k in range(CHUNKS):
            d.ctrl[:6] = q_old + (q_new - q_old) * (k + 1) / CHUNKS
            self.w.run_chunk()
        self.q_cmd = q_new

    def joints(self) -> tuple[np.ndarray, np.ndarray]:
        """(J,) positions rad (fingers: m) and (J,) velocities rad/s (fingers: m/s)."""
        d = self.w.data
        return d.qpos[self.qadr].copy(), d.qvel[self.dadr].copy()



def fk(q: np.ndarray) -> np.ndarray:
    """(..., J >= 3) joint angles, rad (waist, shoulder, elbow first) -> (..., 3) tool-centre point, m.

    The inverse of ``ik`` for the down-pointing gripper it commands: the arm plane's two-link chain
    to the wrist, then straight down to the tool centre."""
    q = np.asarray(q, np.float64)
    waist, shoulder, elbow = q[..., 0], q[..., 1], q[..., 2]
    a1 = shoulder + np.pi / 2  # upper arm above horizontal
    a2 = elbow + shoulder  # forearm
    r = L.UPPER_ARM_M * np.cos(a1) + L.FOREARM_M * np.cos(a2)
    z = L.UPPER_ARM_M * np.sin(a1) + L.FOREARM_M * np.sin(a2) + L.SHOULDER_Z_M - L.WRIST_TO_TCP_M
    return np.stack([-r * np.sin(waist), r * np.cos(waist), z], -1)
