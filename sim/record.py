"""Collect one episode's observations and ground truth, step by step, into a ``LogBundle``."""
from __future__ import annotations

import numpy as np

from schemas.contract import LogBundle
from sim import ACTION_NAMES, CONTROL_HZ, JOINT_NAMES
from sim.primitives import PLAY_LABELS_BY_WORLD

T0_NS = 1_760_000_000_000_000_000  # fixed epoch: logs are reproducible bit for bit
EPISODE_SPACING_NS = 10**12  # each seed's log starts 1000 s after the previous seed's ...
SEED_WRAP = 200_000  # ... modulo this many seeds (ROS header seconds are int32: stay below 2**31 s)


class Recorder:
    def __init__(self, world, seed: int, robot: bool):
        self.w, self.seed, self.robot = world, seed, robot
        self.labels = PLAY_LABELS_BY_WORLD[world.opts.world]  # sim/task_id indexes this tuple
        self.frames: dict[str, list[np.ndarray]] = {c: [] for c in world.cameras}
        self.rows: dict[str, list] = {k: [] for k in ("q", "v", "a", "task", "prim", "obj", "xyz")}
        self.px: dict[str, list] = {c: [] for c in world.cameras}
        self.vis: dict[str, list] = {c: [] for c in world.cameras}

    def observe(self, task: str | None, primitive_index: int, frames: dict[str, np.ndarray] | None = None) -> None:
        """Record the current frame (before this step's action) with its labels; ``frames`` if rendered."""
        for cam, img in (frames if frames is not None else self.w.render()).items():
            self.frames[cam].append(img)
        for cam, (px, vis) in self.w.tracked_px().items():
            self.px[cam].append(px)
            self.vis[cam].append(float(vis))
        if self.robot:
            q, v = self.w.effector.joints()
            self.rows["q"].append(q)
            self.rows["v"].append(v)
        self.rows["task"].append(self.labels.index(task) if task is not None else -1)
        self.rows["prim"].append(primitive_index if task is not None else -1)
        self.rows["obj"].append(self.w.object_state())
        self.rows["xyz"].append(self.w.tracked_point())

    def act(self, action: np.ndarray) -> None:
        self.log_action(action)
        self.w.act(action[:3], float(action[3]))

    def log_action(self, action: np.ndarray) -> None:
        self.rows["a"].append(np.asarray(action, float))

    def __len__(self) -> int:
        return len(self.rows["task"])

    def bundle(self, metadata: dict[str, str] | None = None) -> LogBundle:
        n = len(self)
        t_ns = T0_NS + (self.seed % SEED_WRAP) * EPISODE_SPACING_NS + (np.arange(n) * (1e9 / CONTROL_HZ)).astype(np.int64)
        col = lambda k: np.asarray(self.rows[k], np.float64).reshape(n, -1)  # noqa: E731  (T, D)
        sim = {"task_id": col("task"), "primitive_index": col("prim"), "objects": col("obj"),
               "point_xyz": col("xyz")}
        for cam in self.w.cameras:
            sim[f"px/{cam}"] = np.asarray(self.px[cam], np.float64).reshape(n, 2)  # (T, 2) px
            sim[f"visible/{cam}"] = np.asarray(self.vis[cam], np.float64).reshape(n, 1)
        o = self.w.opts
        b = LogBundle(
            t_ns=t_ns, frames={c: np.stack(f) for c, f in self.frames.items()},
            metadata=dict(metadata or {}), sim=sim, sim_labels=list(self.labels),
            extra={"scene": {"camera_shift_deg": float(o.camera_shift_deg), "axis": o.axis, "ood": bool(o.ood), "ood_variant": int(o.ood),
                                **({"world": o.world} if o.world != "kitchen" else {})}})
        if self.robot:
            b.joint_names, b.action_names = list(JOINT_NAMES), list(ACTION_NAMES)
            b.joint_pos_rad, b.joint_vel_rad_s = col("q"), col("v")
            b.action = np.asarray(self.rows["a"], np.float64).reshape(n, -1)
        return b
