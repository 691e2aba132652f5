"""One control step without torch: an observation -> the policy's inputs, its action chunks -> the action.

Evaluation (``rollout.ChunkRunner``) and the deployed runtime (``pipeline/deploy/``) both run these,
so a robot driving the exported file preprocesses, locates nothing differently (the goal cue:
``goal.locate_goal``) and blends chunks exactly as the evaluation that scored it. Nothing here
imports torch.

Execution modes (``Ensembler(execution=...)``):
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
from typing import Callable, Mapping

import cv2
import numpy as np

from pipeline.errors import StageError

EXECUTIONS = ("ensemble", "replay")
# the evaluate stage's defaults ([stages.evaluate] execution, ensemble_*): what a file without them runs
EXECUTION_DEFAULTS = {"execution": "ensemble", "m": 0.1, "newest_first": False, "average_gripper": True,
                      "gripper_dim": -1}
# proprio arrays of a fixed width; every other proprio key has one value per joint
FIXED_DIMS = {"target_px": 2, "ee_pos_m": 3}


def resize_frames(frames: np.ndarray, size: int) -> np.ndarray:
    """(..., H, W, 3) uint8 -> (..., size, size, 3) uint8 by area averaging (identity if equal)."""
    if frames.shape[-3] == size and frames.shape[-2] == size:
        return frames
    lead = frames.shape[:-3]
    flat = frames.reshape((-1,) + frames.shape[-3:])  # (M, H, W, 3)
    out = np.stack([cv2.resize(f, (size, size), interpolation=cv2.INTER_AREA) for f in flat])
    return out.reshape(lead + (size, size, 3))


def view_stack(frames: Mapping[str, np.ndarray], cameras: tuple[str, ...], size: int) -> np.ndarray:
    """{camera: (H, W, 3) uint8} -> (V, S, S, 3) uint8, the policy's ``cameras`` in order, area-resized."""
    return np.stack([resize_frames(np.asarray(frames[c]), size) for c in cameras])


def proprio_vector(arrays: Mapping[str, np.ndarray], keys: tuple[str, ...]) -> np.ndarray:
    """(..., J_1), (..., J_2) ... of ``keys`` -> (..., J) float32, concatenated in order; a derivable
    key that is absent (``ee_pos_m``: forward kinematics) is computed (pipeline/policy/kinematics.py)."""
    from pipeline.policy.kinematics import derived

    parts = [derived(arrays, k) for k in keys]
    missing = [k for k, v in zip(keys, parts) if v is None]
    if missing:
        raise StageError(f"proprio arrays {missing} are missing (have {sorted(arrays)}). "
                         "Fix: set the policy's proprio keys to arrays the episodes and env observations carry")
    return np.concatenate(parts, -1)


def proprio_dims(keys: tuple[str, ...], total: int) -> list[int]:
    """The width of each proprio array: ``FIXED_DIMS`` for the fixed ones, the rest share ``total`` equally
    (joint positions, velocities: one value per joint)."""
    per_joint = [k for k in keys if k not in FIXED_DIMS]
    left = total - sum(FIXED_DIMS[k] for k in keys if k in FIXED_DIMS)
    if per_joint and left % len(per_joint):
        raise ValueError(f"proprio_dim {total} does not split over {keys}")
    return [FIXED_DIMS[k] if k in FIXED_DIMS else left // len(per_joint) for k in keys]


class Ensembler:
    """Raw action chunks (K, A) -> the action executed at each step (``execution``: see the module doc)."""

    def __init__(self, chunk: int, execution: str = "ensemble", m: float = 0.1, newest_first: bool = False,
                 average_gripper: bool = True, gripper_dim: int = -1):
        if execution not in EXECUTIONS:
            raise ValueError(f"execution must be one of {EXECUTIONS}, got {execution!r}")
        self.k, self.execution, self.m = int(chunk), execution, float(m)
        self.newest_first, self.average_gripper, self.gripper_dim = newest_first, average_gripper, gripper_dim
        self.reset()

    def reset(self) -> None:
        self.t = 0  # steps done since the reset
        self.queue: deque[np.ndarray] = deque()  # replay: actions left to play
        self.preds: list[tuple[int, np.ndarray]] = []  # ensemble: (query step, (K, A) chunk)

    def needs_query(self) -> bool:
        """Whether this step reads a new chunk (replay: only when the last one is played out)."""
        return self.execution == "ensemble" or not self.queue

    def step(self, query: Callable[[], np.ndarray]) -> np.ndarray:
        """One step: ``query()`` -> (K, A) raw chunk, called only when ``needs_query``. -> (A,) float64."""
        if self.execution == "replay":
            if not self.queue:
                self.queue.extend(query())
            a = self.queue.popleft()
        else:
            self.preds.append((self.t, query()))
            self.preds = [(s, c) for s, c in self.preds if self.t - s < self.k]
            acts = np.stack([c[self.t - s] for s, c in self.preds])  # (n, A), oldest first
            rank = np.arange(len(acts))[::-1] if self.newest_first else np.arange(len(acts))
            w = np.exp(-self.m * rank)
            a = (w[:, None] * acts).sum(0) / w.sum()
            if not self.average_gripper:
                a[self.gripper_dim] = acts[-1, self.gripper_dim]  # the newest prediction's command
        self.t += 1
        return np.asarray(a, np.float64)
