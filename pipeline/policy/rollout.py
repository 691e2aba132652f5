"""Running a chunk policy closed-loop.

Execution modes (``ChunkRunner(execution=...)``):
- ``ensemble`` (default, ACT's temporal ensembling): query every step; the action for step t
  averages every chunk that covers t, with weights exp(-m * i). ``newest_first=False`` (ACT's
  order) gives i = 0 to the oldest prediction, so with m = 0.1 the executed action mostly reflects
  observations ~0.4 s old; ``newest_first=True`` gives i = 0 to the newest. ``average_gripper=False``
  takes the gripper command (``gripper_dim``) from the newest prediction instead of averaging it:
  an average of open and close is neither.
- ``replay``: query every K steps and play the chunk open-loop (K times fewer queries).
"""
from __future__ import annotations

from collections import deque
from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch

from pipeline.policy.data import Normaliser, proprio_vector
from pipeline.policy.model import ChunkPolicy, resize_frames

EXECUTIONS = ("ensemble", "replay")


class ChunkRunner:
    def __init__(self, policy: ChunkPolicy, norm: Normaliser, execution: str = "ensemble", m: float = 0.1,
                 newest_first: bool = False, average_gripper: bool = True, gripper_dim: int = -1):
        if execution not in EXECUTIONS:
            raise ValueError(f"execution must be one of {EXECUTIONS}, got {execution!r}")
        self.policy, self.norm, self.execution, self.m = policy.eval(), norm, execution, m
        self.newest_first, self.average_gripper, self.gripper_dim = newest_first, average_gripper, gripper_dim
        self.dev = next(policy.parameters()).device
        self.k = policy.cfg.chunk
        self.reset()

    def reset(self) -> None:
        self.t = 0
        self.queue: deque[np.ndarray] = deque()  # replay: actions left to play
        self.preds: list[tuple[int, np.ndarray]] = []  # ensemble: (query step, (K, A) chunk)

    @torch.no_grad()
    def query(self, obs: dict[str, Any]) -> np.ndarray:
        """obs as the env gives it -> raw action chunk (K, A)."""
        cfg = self.policy.cfg
        frames = np.stack([resize_frames(np.asarray(obs["frames"][c]), cfg.image_size) for c in cfg.cameras])  # (V, S, S, 3)
        q = self.norm.proprio(proprio_vector(obs, cfg.proprio_keys)[None])  # (1, J)
        out = self.policy(torch.from_numpy(frames[None]).to(self.dev), torch.from_numpy(q).to(self.dev))
        return self.norm.unaction(out[0].cpu().numpy())  # (K, A)

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        if self.execution == "replay":
            if not self.queue:
                self.queue.extend(self.query(obs))
            a = self.queue.popleft()
        else:
            self.preds.append((self.t, self.query(obs)))
            self.preds = [(s, c) for s, c in self.preds if self.t - s < self.k]
            acts = np.stack([c[self.t - s] for s, c in self.preds])  # (n, A), oldest first
            rank = np.arange(len(acts))[::-1] if self.newest_first else np.arange(len(acts))
            w = np.exp(-self.m * rank)
            a = (w[:, None] * acts).sum(0) / w.sum()
            if not self.average_gripper:
                a[self.gripper_dim] = acts[-1, self.gripper_dim]  # the newest prediction's command
        self.t += 1
        return np.asarray(a, np.float64)


@dataclass(frozen=True)
class Rollout:
    """One closed-loop episode, as ``rollout`` returns it."""

    success: bool  # the task's detector fired within the horizon
    progress: float  # the world's partial success in [0, 1] (for cook: the share of its subtasks done)
    steps: int  # actions executed (5 Hz); fewer than the horizon when it succeeded early
    diagnostics: dict[str, float]  # scoring only, from sim state (names carry units: closest_xy_m)
    subtasks: dict[str, bool]  # per-subtask success, where the task has subtasks
    frames: dict[str, np.ndarray]  # camera -> (T, S, S, 3) uint8 views seen (keep_frames only)
    actions: np.ndarray  # (T, A) float32 actions executed


def rollout(env, act: Callable[[dict], np.ndarray], task: str, seed: int, horizon: int,
            keep_frames: bool = False) -> Rollout:
    """One seeded episode of at most ``horizon`` steps; stops early on success."""
    obs = env.reset(task, seed)
    if hasattr(act, "reset"):
        act.reset()
    frames: dict[str, list[np.ndarray]] = {}
    actions = []
    success = False
    for _ in range(horizon):
        if keep_frames:
            for cam, f in obs["frames"].items():
                frames.setdefault(cam, []).append(np.asarray(f))
        a = act(obs)
        actions.append(a)
        obs = env.step(a)
        if env.success():
            success = True
            break
    sub = env.subtask_success() if hasattr(env, "subtask_success") else None
    diag = env.diagnostics() if hasattr(env, "diagnostics") else {}  # scoring only (sim state)
    return Rollout(success=bool(success), progress=float(env.progress()), steps=len(actions), diagnostics=diag,
                   subtasks=dict(sub) if sub else {}, frames={c: np.stack(v) for c, v in frames.items()},
                   actions=np.asarray(actions, np.float32))
