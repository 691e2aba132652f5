"""Deterministic synthetic play and hand logs, for tests and for ``make demo`` before the simulator.

A coloured disc (the orange gripper marker in play logs, a skin-coloured "hand" in hand logs,
colours from ``sim/appearance.py``) moves between
waypoints over a textured background, pausing between motions. Play logs also carry joint
states from a toy arm (joint velocities drop to ~0 in the pauses) and the action sent (the
next frame's joint targets plus a gripper command). Ground truth under ``sim``:

- ``task_id`` (T,)            index into ``sim_labels``, the task of the current motion, -1 in pauses
- ``primitive_index`` (T,)    0, 1, 2... per motion, -1 in pauses
- ``px/<camera>`` (T, 2)      the disc centre in pixels (x right, y down)
- ``visible/<camera>`` (T,)   1.0 where the disc centre is inside the image

Same seed -> same bundle, bit for bit.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from schemas.contract import CAMERAS, DEMO_METADATA_KEYS, LogBundle

TASKS = ("reach_block", "press_button", "open_microwave")
T0_NS = 1_700_000_000_000_000_000  # a fixed epoch so logs are reproducible
N_JOINTS = 6


def _background(rng: np.random.Generator, h: int, w: int, tint: tuple[int, int, int]) -> np.ndarray:
    """(H, W, 3) uint8: a blocky grey texture, tinted (trackers need something to hold on to).

    Low saturation and a cool tint, so nothing in it is orange or skin-coloured (the colour
    contract of sim/appearance.py, which offline pointers rely on)."""
    coarse = rng.integers(0, 255, size=(max(h // 8, 2), max(w // 8, 2), 1)).astype(np.float32)
    big = np.kron(coarse, np.ones((8, 8, 1), np.float32))[:h, :w]
    big = np.pad(big, ((0, h - big.shape[0]), (0, w - big.shape[1]), (0, 0)), mode="edge")
    return (0.6 * big + 0.4 * np.asarray(tint, np.float32)).clip(0, 255).astype(np.uint8)


def _rgb(rgba) -> tuple[int, int, int]:
    return tuple(int(round(255 * c)) for c in rgba[:3])  # type: ignore[return-value]


def _path(rng: np.random.Generator, n: int, n_motions: int, move: int, pause: int):
    """Waypoint path in [0.15, 0.85]^2 (normalised) -> (n, 2) positions, motion index per frame."""
    xy, motion = [], []
    p = rng.uniform(0.15, 0.85, 2)
    m = 0
    while len(xy) < n:
        xy += [p] * pause
        motion += [-1] * pause
        q = rng.uniform(0.15, 0.85, 2)
        s = np.linspace(0.0, 1.0, move + 1)[1:]
        s = s * s * (3 - 2 * s)  # smoothstep: starts and stops gently
        xy += [p + (q - p) * si for si in s]
        motion += [m % max(n_motions, 1)] * move
        p, m = q, m + 1
    return np.asarray(xy[:n]), np.asarray(motion[:n])


def _render(bg: np.ndarray, cx: np.ndarray, cy: np.ndarray, r: float, colour) -> np.ndarray:
    """(T, H, W, 3) frames: the background with a disc of radius r px at each (cx, cy)."""
    h, w = bg.shape[:2]
    yy, xx = np.mgrid[0:h, 0:w]
    out = np.repeat(bg[None], len(cx), axis=0)
    for i in range(len(cx)):
        mask = (xx - cx[i]) ** 2 + (yy - cy[i]) ** 2 <= r * r
        out[i][mask] = colour
    return out


def _bundle(seed: int, n_frames: int, width: int, height: int, cameras, fps: float, n_motions: int,
            colour, tint, move: int, pause: int):
    rng = np.random.default_rng(seed)
    xy, motion = _path(rng, n_frames, n_motions, move, pause)
    t_ns = T0_NS + seed * 10**12 + (np.arange(n_frames) * (1e9 / fps)).astype(np.int64)
    frames, sim = {}, {}
    for c, cam in enumerate(cameras):
        # each camera sees the scene from a slightly different place (a shift and a scale)
        sx, ox = (1.0, 0.0) if c == 0 else (0.8, 0.1)
        px = np.stack([(ox + sx * xy[:, 0]) * width, (ox + sx * xy[:, 1]) * height], 1)  # (T, 2) px
        bg = _background(rng, height, width, tint)
        frames[cam] = _render(bg, px[:, 0], px[:, 1], max(min(width, height) / 12, 2.0), colour)
        sim[f"px/{cam}"] = px.astype(np.float64)
        inside = (px[:, 0] >= 0) & (px[:, 0] < width) & (px[:, 1] >= 0) & (px[:, 1] < height)
        sim[f"visible/{cam}"] = inside.astype(np.float64)
    task_of_motion = rng.integers(0, len(TASKS), max(n_motions, 1))
    sim["task_id"] = np.where(motion >= 0, task_of_motion[np.maximum(motion, 0)], -1).astype(np.float64)
    sim["primitive_index"] = motion.astype(np.float64)
    return rng, xy, t_ns, frames, sim


def synthetic_play(seed: int = 0, n_frames: int = 60, width: int = 96, height: int = 96,
                   cameras: tuple[str, ...] = CAMERAS[:1], fps: float = 10.0, n_motions: int = 3,
                   move: int = 8, pause: int = 4) -> LogBundle:
    """A play log: frames, joint states, actions and ground truth, all at the frame times."""
    from sim.appearance import GRIPPER_MARKER_RGBA  # the simulator's gripper marker colour (orange)

    rng, xy, t_ns, frames, sim = _bundle(seed, n_frames, width, height, cameras, fps, n_motions,
                                         _rgb(GRIPPER_MARKER_RGBA), (60, 90, 140), move, pause)
    # toy arm: joints are smooth functions of the gripper position, so they stop when it stops
    mix = rng.normal(0, 1, (2, N_JOINTS))
    pos = (xy - 0.5) @ mix + rng.normal(0, 0.2, N_JOINTS)  # (T, J) rad
    vel = np.gradient(pos, 1.0 / fps, axis=0) if n_frames > 1 else np.zeros_like(pos)  # (T, J) rad/s, 0 in pauses
    grip = (sim["primitive_index"] >= 0).astype(np.float64)[:, None]  # (T, 1) closed while moving
    action = np.concatenate([np.vstack([pos[1:], pos[-1:]]), grip], 1)  # (T, J+1): next targets
    return LogBundle(
        t_ns=t_ns, frames=frames, joint_names=[f"joint{j + 1}" for j in range(N_JOINTS)],
        joint_pos_rad=pos, joint_vel_rad_s=vel, action=action,
        action_names=[f"joint{j + 1}" for j in range(N_JOINTS)] + ["gripper"],
        sim=sim, sim_labels=list(TASKS), extra={"scene": {"seed": seed, "kind": "synthetic_play"}},
    )


def synthetic_hand(seed: int = 0, n_frames: int = 45, width: int = 96, height: int = 96,
                   cameras: tuple[str, ...] = CAMERAS[:1], fps: float = 10.0, task: str = "reach_block",
                   n_subtasks: int = 3, move: int = 8, pause: int = 4) -> LogBundle:
    """A hand demo: frames only, plus task metadata and ground truth."""
    from sim.appearance import HAND_SKIN_RGBA

    _, _, t_ns, frames, sim = _bundle(seed + 10_000, n_frames, width, height, cameras, fps, n_subtasks,
                                      _rgb(HAND_SKIN_RGBA), (70, 120, 90), move, pause)
    meta = dict(zip(DEMO_METADATA_KEYS, (task, str(n_subtasks))))
    return LogBundle(t_ns=t_ns, frames=frames, metadata=meta, sim=sim, sim_labels=list(TASKS),
                     extra={"scene": {"seed": seed, "kind": "synthetic_hand", "task": task}})


def write_dataset(root: str | Path, n_play: int = 4, n_hand: int = 1, seed: int = 0, **kw) -> dict[str, list[Path]]:
    """``root/play/play_XXX.mcap`` and ``root/hand/hand_XXX.mcap``; existing files are kept."""
    from pipeline.logs.write import write_mcap

    root = Path(root)
    out: dict[str, list[Path]] = {"play": [], "hand": []}
    for kind, n, make in (("play", n_play, synthetic_play), ("hand", n_hand, synthetic_hand)):
        for i in range(n):
            p = root / kind / f"{kind}_{i:03d}.mcap"
            if not p.exists():
                write_mcap(p, make(seed=seed + i, **kw))
            out[kind].append(p)
    return out
