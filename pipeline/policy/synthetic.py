"""Synthetic episodes and retrieved sets: a toy world for policy tests and experiments (no simulator needed).

The matching evaluation env is ``pipeline.policy.toyenv`` (env "toy")."""
from __future__ import annotations

import numpy as np

from schemas.artefact import Artefact

CAMS = ("external", "over_shoulder")
THREADS = 1  # torch threads of every policy test (tests/policy/synth.py's fixture sets it), and a training param
TINY = dict(image_size=16, d_model=32, n_heads=2, n_layers=3, ff_dim=64, tokens_per_view=2,
            conv_channels=(8, 16), keypoints=4, threads=THREADS,
            goal="none")  # PretrainParams fields for a tiny, fast model (no goal cue: tests/stages/test_goal.py has it)


def episode(seed: int, t: int = 24, j: int = 4, a: int = 3, size: int = 32, kind: str = "play", task=None) -> Artefact:
    """A square moves across the views; the action is its velocity, the proprio its position."""
    rng = np.random.default_rng(seed)
    xy = np.cumsum(rng.normal(0, 1.0, (t, 2)), 0) + size / 2  # (T, 2) px
    xy = np.clip(xy, 2, size - 3)
    frames = np.zeros((t, size, size, 3), np.uint8)
    for i, (x, y) in enumerate(xy.astype(int)):
        frames[i, y - 2:y + 2, x - 2:x + 2] = (0, 255, 0)
    q = np.zeros((t, j), np.float32)
    q[:, :2] = xy / size
    act = np.zeros((t, a), np.float32)
    act[:-1, :2] = np.diff(xy, axis=0) / 2
    act[:, 2] = (xy[:, 0] > size / 2)
    arrays = {f"frames/{c}": frames for c in CAMS}
    arrays.update(t_ns=np.arange(t, dtype=np.int64) * 200_000_000, joint_pos_rad=q,
                  joint_vel_rad_s=np.gradient(q, axis=0).astype(np.float32), action=act)
    return Artefact("episode", 1, arrays, {"kind": kind, "task": task, "cameras": list(CAMS)})


def play_set(n: int = 3, **kw) -> dict[str, Artefact]:
    return {f"{i:064x}": episode(i, **kw) for i in range(n)}


def retrieved(episodes: dict[str, Artefact], k: int = 4, seed: int = 0) -> Artefact:
    rng = np.random.default_rng(seed)
    ids = sorted(episodes)
    li = rng.integers(0, len(ids), k).astype(np.int32)
    starts = rng.integers(0, 10, k)
    win = np.stack([starts, starts + rng.integers(4, 12, k)], 1).astype(np.int64)
    cost = rng.uniform(0, 3, k)
    weight = np.clip(np.exp(-cost) * 50, 0.01, 100)
    return Artefact("retrieved", 1, {"log_index": li, "window": win, "cost": cost, "weight": weight,
                                     "query": np.zeros(k, np.int32)},
                    {"log_ids": ids, "method": "hand", "k": k, "m": 10, "task": "reach_green_block"})


def primitive_episode(seed: int, t: int = 40, seg: int = 8, speed_px: float = 1.5, size: int = 32) -> tuple[Artefact, list]:
    """Play with two primitives, 'right' and 'left' (seg steps each, random order); returns (episode, segments)."""
    rng = np.random.default_rng(seed)
    xy = np.zeros((t, 2))
    xy[0] = rng.uniform(8, 24, 2)
    act = np.zeros((t, 3), np.float32)
    segs = []
    for s in range(0, t, seg):
        d = rng.choice([-1.0, 1.0])
        segs.append(("right" if d > 0 else "left", s, min(s + seg, t)))
        for i in range(s, min(s + seg, t)):
            act[i, 0] = d * speed_px / 2 + rng.normal(0, 0.05)
            if i + 1 < t:
                xy[i + 1] = np.clip(xy[i] + act[i, :2] * 2, 0, size - 1)
    ep = episode(seed, t=t, size=size)
    frames = np.zeros((t, size, size, 3), np.uint8)
    for i, (x, y) in enumerate(np.clip(xy, 2, size - 3).astype(int)):
        frames[i, y - 2:y + 2, x - 2:x + 2] = (0, 255, 0)
    q = np.zeros((t, 4), np.float32)
    q[:, :2] = xy / size
    ep.arrays.update({f"frames/{c}": frames for c in CAMS})
    vel = np.diff(q, axis=0, prepend=q[:1])  # per step, as ToyEnv reports it
    ep.arrays.update(joint_pos_rad=q, joint_vel_rad_s=vel, action=act)
    return ep, segs


def primitive_play(n: int = 6) -> tuple[dict[str, Artefact], Artefact]:
    """Play episodes and a 'retrieved' set holding exactly their 'right' segments."""
    eps, li, win = {}, [], []
    for i in range(n):
        ep, segs = primitive_episode(100 + i)
        eps[f"{i:064x}"] = ep
        for name, s, e in segs:
            if name == "right":
                li.append(i)
                win.append((s, e))
    k = len(li)
    ret = Artefact("retrieved", 1, {"log_index": np.array(li, np.int32), "window": np.array(win, np.int64),
                                    "cost": np.ones(k), "weight": np.ones(k), "query": np.zeros(k, np.int32)},
                   {"log_ids": sorted(eps), "method": "hand", "k": k, "m": k, "task": "right"})
    return eps, ret

