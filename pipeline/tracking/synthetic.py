"""Synthetic videos with known target pixels, rendered with OpenCV (4x supersampled).

Play: a grey arm ending in an orange marker sphere over a textured table; hand: a skin-coloured
palm (a flat lit ellipse over a shaded one) with fingers and a blue sleeve. Ground truth: the sphere centre / the palm centre, in
the pixel-centre convention x = i. An optional occluder hides the target for some frames.
"""
from __future__ import annotations

import cv2
import numpy as np

from schemas.artefact import Artefact

SS = 4  # supersampling factor
ORANGE = (255, 115, 0)
SKIN = (230, 179, 140)
SKIN_TOP = (255, 239, 188)  # the sim's lit palm top (albedo 0.9, 0.7, 0.55 clipped at white)
SKIN_SIDE = (192, 150, 118)


def _big(v: float) -> int:  # small-pixel coordinate -> supersampled int coordinate (shift 0)
    return int(round(v * SS + (SS - 1) / 2))


def background(h: int, w: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    noise = cv2.resize(rng.uniform(0, 1, (h // 8, w // 8, 3)).astype(np.float32), (w * SS, h * SS),
                       interpolation=cv2.INTER_CUBIC)
    base = np.array([90, 110, 150], np.float32)  # bluish-grey table
    img = base + 60 * (noise - 0.5)
    cv2.rectangle(img, (_big(w * 0.1), _big(h * 0.1)), (_big(w * 0.3), _big(h * 0.25)), (40, 160, 60), -1)
    return np.clip(img, 0, 255).astype(np.uint8)


def path(T: int, w: int, h: int, seed: int = 0) -> np.ndarray:
    """(T, 2) px: a smooth random path with pauses, moving up to ~6 px per frame."""
    rng = np.random.default_rng(seed)
    knots = rng.uniform([0.2 * w, 0.25 * h], [0.8 * w, 0.8 * h], size=(T // 8 + 2, 2))
    t = np.linspace(0, len(knots) - 1, T)
    return np.stack([np.interp(t, np.arange(len(knots)), knots[:, d]) for d in range(2)], 1)


def render(kind: str, xy: np.ndarray, h: int = 128, w: int = 128, occlude: tuple[int, int] | None = None,
           seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """-> frames (T, h, w, 3) uint8, visible (T,) bool."""
    bg = background(h, w, seed)
    frames, vis = [], np.ones(len(xy), bool)
    for t, (x, y) in enumerate(xy):
        img = bg.copy()
        X, Y = _big(x), _big(y)
        if kind == "play":
            cv2.line(img, (_big(w * 0.5), _big(h - 1)), (X, Y + 3 * SS), (150, 150, 155), 3 * SS)
            cv2.circle(img, (X, Y), int(2.6 * SS), ORANGE, -1, cv2.LINE_AA)
            cv2.circle(img, (X - SS, Y - SS), SS, (255, 170, 90), -1, cv2.LINE_AA)  # highlight
        else:  # like the sim's hand: a lit flat palm top, shaded front face, curved fingers, blue sleeve
            cv2.line(img, (X, Y), (X + 2 * SS, _big(h - 1)), (50, 75, 140), 7 * SS)
            cv2.ellipse(img, (X, Y + 2 * SS), (int(6 * SS), int(5 * SS)), 0, 0, 360, SKIN_SIDE, -1, cv2.LINE_AA)
            for k, dx in enumerate((-4, -1.5, 1.5, 4)):  # fingers
                cv2.line(img, (X + int(dx * SS), Y - 3 * SS), (X + int(dx * 1.6 * SS), Y - int((11 - abs(dx)) * SS)),
                         (235 + 5 * k, 200 + 10 * k, 160 + 8 * k), int(1.6 * SS))
            cv2.ellipse(img, (X, Y), (int(6 * SS), int(5 * SS)), 0, 0, 360, SKIN_TOP, -1, cv2.LINE_AA)
        if occlude and occlude[0] <= t < occlude[1]:
            cv2.rectangle(img, (X - 12 * SS, Y - 12 * SS), (X + 12 * SS, Y + 12 * SS), (120, 80, 60), -1)
            vis[t] = False
        frames.append(cv2.resize(img, (w, h), interpolation=cv2.INTER_AREA))
    return np.stack(frames), vis


def episode(kind: str = "play", T: int = 40, h: int = 128, w: int = 128, occlude=None, seed: int = 0,
            joint_vel: np.ndarray | None = None, n_subtasks: int | None = None):
    """-> (episode Artefact, ground-truth xy (T, 2), visible (T,))."""
    xy = path(T, w, h, seed)
    frames, vis = render(kind, xy, h, w, occlude, seed)
    arrays = {"frames/external": frames, "t_ns": (np.arange(T) * 200_000_000).astype(np.int64)}
    if kind == "play":
        vel = joint_vel if joint_vel is not None else np.zeros((T, 7), np.float32)
        arrays["joint_vel_rad_s"] = vel.astype(np.float32)
        arrays["joint_pos_rad"] = np.cumsum(vel, 0).astype(np.float32) * 0.2
    meta = {"log_id": f"{kind}{seed:04d}" + "0" * 56, "kind": kind, "cameras": ["external"], "width": w,
            "height": h, "fps": 5.0, "n_subtasks": n_subtasks}
    # ground truth in the artefacts' convention: pixel i covers [i, i+1), centre i + 0.5
    return Artefact("episode", 1, arrays, meta), (xy + 0.5).astype(np.float32), vis
