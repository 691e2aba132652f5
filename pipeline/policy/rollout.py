"""Running a chunk policy closed-loop: ``ChunkRunner`` is the torch policy's control step, its
preprocessing and temporal ensembling the torch-free ``control`` module's (execution modes there),
which the deployed runtime (pipeline/deploy/) runs too.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Callable

import numpy as np
import torch

from pipeline.policy.control import EXECUTIONS, Ensembler, proprio_vector, view_stack  # noqa: F401 - EXECUTIONS re-exported
from pipeline.policy.data import Normaliser
from pipeline.policy.model import ChunkPolicy
from pipeline.policy.observation import observation


class ChunkRunner:
    def __init__(self, policy: ChunkPolicy, norm: Normaliser, execution: str = "ensemble", m: float = 0.1,
                 newest_first: bool = False, average_gripper: bool = True, gripper_dim: int = -1):
        self.ens = Ensembler(policy.cfg.chunk, execution, m, newest_first, average_gripper, gripper_dim)
        self.policy, self.norm, self.execution, self.m = policy.eval(), norm, execution, m
        self.newest_first, self.average_gripper, self.gripper_dim = newest_first, average_gripper, gripper_dim
        self.dev = next(policy.parameters()).device
        self.k = policy.cfg.chunk

    @property
    def t(self) -> int:  # steps since the reset
        return self.ens.t

    def reset(self) -> None:
        self.ens.reset()

    @torch.no_grad()
    def query(self, obs: dict[str, Any]) -> np.ndarray:
        """obs as the env gives it -> raw action chunk (K, A)."""
        cfg = self.policy.cfg
        frames = view_stack(obs["frames"], cfg.cameras, cfg.image_size)  # (V, S, S, 3)
        q = self.norm.proprio(proprio_vector(obs, cfg.proprio_keys)[None])  # (1, J)
        out = self.policy(torch.from_numpy(frames[None]).to(self.dev), torch.from_numpy(q).to(self.dev))
        return self.norm.unaction(out[0].cpu().numpy())  # (K, A)

    def __call__(self, obs: dict[str, Any]) -> np.ndarray:
        return self.ens.step(lambda: self.query(obs))


@dataclass(frozen=True)
class Rollout:
    """One closed-loop episode, as ``rollout`` returns it."""

    success: bool  # the task's detector fired within the horizon
    progress: float  # the world's partial success in [0, 1] (for cook: the share of its subtasks done)
    steps: int  # actions executed (5 Hz); fewer than the horizon when it succeeded early
    diagnostics: dict[str, float]  # scoring only, from sim state (names carry units: closest_xy_m)
    subtasks: dict[str, bool]  # per-subtask success, where the task has subtasks
    rivals: dict[str, bool]  # the task's group siblings: whether each was done instead (the demo swap)
    switched_at: list[int]  # the steps the cue's sequencer moved on at (policy side; empty without one)
    frames: dict[str, np.ndarray]  # camera -> (T, S, S, 3) uint8 views seen (keep_frames only)
    trace: dict[str, np.ndarray]  # keep_frames and a sequenced cue: per step cue (T, 2), subtask (T,), switch_signal (T,)
    actions: np.ndarray  # (T, A) float32 actions executed


def rollout(env, act: Callable[[dict], np.ndarray], task: str, seed: int, horizon: int,
            keep_frames: bool = False) -> Rollout:
    """One seeded episode of at most ``horizon`` steps; stops early on success. ``act`` sees each step's
    ``observation`` only (sensor arrays, pipeline/policy/observation.py); the env's scoring calls come after."""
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
        a = act(observation(obs))
        actions.append(a)
        obs = env.step(a)
        if env.success():
            success = True
            break
    sub = env.subtask_success() if hasattr(env, "subtask_success") else None
    diag = env.diagnostics() if hasattr(env, "diagnostics") else {}  # scoring only (sim state)
    rivals = env.rivals() if hasattr(env, "rivals") else {}
    # the cue's sequencer runs in the env's cue wrapper (goal.GoalEnv) or, deployed, inside the actor
    switched = env.switched_at() if hasattr(env, "switched_at") else act.switched_at() if hasattr(act, "switched_at") else []
    trace = {k: v[:len(actions)] for k, v in env.trace().items()} if keep_frames and hasattr(env, "trace") else {}
    return Rollout(success=bool(success), progress=float(env.progress()), steps=len(actions), diagnostics=diag,
                   subtasks=dict(sub) if sub else {}, rivals=dict(rivals), switched_at=list(switched), trace=trace, frames={c: np.stack(v) for c, v in frames.items()},
                   actions=np.asarray(actions, np.float32))
