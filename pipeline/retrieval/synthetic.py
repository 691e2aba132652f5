"""A toy retrieval world for tests and benchmarks: artefacts shaped like the real upstream ones.

Each task is a 2D gripper path template (a distinct curve). A play log is a random sequence
of task instances (time-warped, scaled, noisy) separated by short idle pauses; its frame
embeddings encode which object is about to move (first frame) and where it ended (last frame),
plus noise. A hand demo performs one task (or a sequence, like ``cook``) with human timing.
Produces ``paths``, ``embedding``, ``segment`` and ``groundtruth`` artefacts exactly as the
upstream stages and the simulator's ground truth lay them out.
"""
from __future__ import annotations

import numpy as np

from schemas.artefact import Artefact

TASKS = ("reach_green_block", "press_button", "close_microwave", "slide_pot")


def _template(task: int, n: int) -> np.ndarray:
    """(n, 2) positions of task ``task`` in normalised image coordinates."""
    s = np.linspace(0.0, 1.0, n)
    ang = 2.0 * np.pi * task / len(TASKS)
    d = np.array([np.cos(ang), np.sin(ang)])
    perp = np.array([-d[1], d[0]])
    bend = np.sin(np.pi * s * (1 + task % 2)) * (0.3 if task % 2 else -0.2)
    return 0.5 + 0.25 * (s[:, None] * d + bend[:, None] * perp)


def _instance(rng, task: int, n: int, noise: float) -> np.ndarray:
    warp = np.sort(rng.uniform(0, 1, n)) * 0.4 + np.linspace(0, 1, n) * 0.6  # monotone time warp
    warp = (warp - warp[0]) / max(warp[-1] - warp[0], 1e-9)
    base = _template(task, 200)
    xy = np.stack([np.interp(warp, np.linspace(0, 1, 200), base[:, k]) for k in range(2)], 1)
    xy = (xy - xy[0]) * rng.uniform(0.85, 1.15) + rng.uniform(0.3, 0.7, 2)
    return xy + rng.normal(0, noise, xy.shape)


def _emb_for(rng, task: int, n: int, dim: int, scene: np.ndarray) -> np.ndarray:
    """(n, dim): scene + object-of-task cue that fades from the first to the last frame."""
    cue = np.zeros((2, dim))
    cue[0, (2 * task) % dim] = 1.0  # object about to be manipulated
    cue[1, (2 * task + 1) % dim] = 1.0  # that object's end state
    s = np.linspace(0, 1, n)[:, None]
    return scene + (1 - s) * cue[0] + s * cue[1] + rng.normal(0, 0.05, (n, dim))


def _artefacts(xy: np.ndarray, emb: np.ndarray, bounds: np.ndarray, task_id: np.ndarray, meta: dict):
    rel, offs = [], [0]
    for a, b in bounds:
        r = np.diff(xy[a:b], axis=0)  # (L-1, 2): steps within the segment
        rel.append(r)
        offs.append(offs[-1] + len(r))
    paths = Artefact("paths", 1, {"rel_xy": np.concatenate(rel).astype(np.float32),
                                  "offsets": np.asarray(offs, np.int64), "bounds": bounds.astype(np.int64)},
                     {"normalised_by": [128, 128], **meta})
    embed = Artefact("embedding", 1, {"emb": emb.astype(np.float32)}, {"backend": "synthetic", "dim": emb.shape[1]})
    segment = Artefact("segment", 1, {"bounds": bounds.astype(np.int64)}, {"method": "synthetic", **meta})
    gt = Artefact("groundtruth", 1, {"task_id": task_id.astype(np.float32)[:, None]},
                  {"labels": list(TASKS), "scene": meta.get("scene", {}), "task": meta.get("task")})
    return paths, embed, segment, gt


def play_log(rng, n_segments: int = 20, dim: int = 16, noise: float = 0.004, lengths=(15, 40)):
    """(paths, embed, segment, groundtruth) of one play log."""
    scene = rng.normal(0, 0.02, dim)
    xy, emb, ids, bounds, t = [], [], [], [], 0
    for _ in range(n_segments):
        task = int(rng.integers(len(TASKS)))
        n = int(rng.integers(*lengths))
        pause = int(rng.integers(2, 5))
        seg_xy = np.concatenate([_instance(rng, task, n, noise), np.repeat(np.zeros((1, 2)), pause, 0)])
        seg_xy[n:] = seg_xy[n - 1] + rng.normal(0, noise / 4, (pause, 2))
        xy.append(seg_xy)
        emb.append(_emb_for(rng, task, n + pause, dim, scene))
        ids.append(np.concatenate([np.full(n, task), np.full(pause, -1)]))
        bounds.append((t, t + n + pause))
        t += n + pause
    return _artefacts(np.concatenate(xy), np.concatenate(emb), np.asarray(bounds), np.concatenate(ids), {})


def hand_demo(rng, tasks: tuple[int, ...], dim: int = 16, noise: float = 0.003, speed: float = 0.7,
              scene: dict | None = None):
    """(paths, embed, segment, groundtruth) of a hand demo performing ``tasks`` in order."""
    sc = rng.normal(0, 0.02, dim) + 0.05  # hands look a little different from the robot
    xy, emb, ids, bounds, t = [], [], [], [], 0
    for task in tasks:
        n = int(27 * speed) + int(rng.integers(0, 4))
        xy.append(_instance(rng, task, n, noise))
        emb.append(_emb_for(rng, task, n, dim, sc))
        ids.append(np.full(n, task))
        bounds.append((t, t + n))
        t += n
    meta = {"task": TASKS[tasks[0]] if len(tasks) == 1 else "cook", "scene": scene or {}}
    return _artefacts(np.concatenate(xy), np.concatenate(emb), np.asarray(bounds), np.concatenate(ids), meta)
