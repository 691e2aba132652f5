"""A toy evaluation env matching pipeline.policy.synthetic episodes, registered as env "toy"."""
from __future__ import annotations

import numpy as np

from pipeline.policy.envs import ENVS


class ToyEnv:
    def __init__(self, image_size: int = 32, cameras=("external", "over_shoulder")):
        self.size, self.cameras = image_size, tuple(cameras)
        self.resets: list[tuple[str, int]] = []

    def _obs(self):
        f = np.zeros((self.size, self.size, 3), np.uint8)
        x, y = np.clip(self.xy, 2, self.size - 3).astype(int)
        f[y - 2:y + 2, x - 2:x + 2] = (0, 255, 0)
        q = np.zeros(4, np.float32)
        q[:2] = self.xy / self.size
        v = np.zeros(4, np.float32)
        v[:2] = (self.xy - self.prev) / self.size  # per step, as synth.primitive_episode logs it
        return {"frames": {c: f for c in self.cameras}, "joint_pos_rad": q, "joint_vel_rad_s": v}

    def reset(self, task, seed):
        self.task, self.resets = task, self.resets + [(task, seed)]
        self.xy = np.random.default_rng(seed).uniform(8, 24, 2)
        self.prev = self.xy.copy()
        return self._obs()

    def step(self, action):
        self.prev = self.xy
        self.xy = np.clip(self.xy + np.asarray(action[:2]) * 2, 0, self.size - 1)
        return self._obs()

    def success(self):
        return bool(self.xy[0] > 26)

    def progress(self):
        return float(min(self.xy[0] / 26, 1.0))

    def subtask_success(self):
        return {"x_half": bool(self.xy[0] > 20), "y_half": bool(self.xy[1] > 20)} if self.task == "cook" else {}


if "toy" not in ENVS:
    ENVS.add("toy", lambda image_size, cameras: ToyEnv(image_size, cameras))
