"""``layout`` embedder (offline default): coarse colour layout + where the effector is. No weights.

Two parts, concatenated (D = 3 grid^2 + 2):
- the frame area-averaged down to ``grid x grid`` cells in CIE Lab, each channel scaled to about
  [-1, 1] (L / 50 - 1, a / 128, b / 128): object state that changes big areas (the microwave
  door, the lid on the pot) and the scene's layout;
- the effector's image position (x / W, y / H) x ``effector_weight``, found per frame with the
  colour pointer's detector (orange marker in play logs, the hand in hand logs; frames where it
  is not found are interpolated, see ``pipeline.tracking.fill``). The effector position is the
  agent-independent cue the layout lacks: a play frame shows an arm, a hand frame a hand, and on
  the layout alone the first/last-frame filter ranks play segments at chance.
Measured on 10 simulated play logs and 33 hand demos: mean AUC of the HAND visual-filter cost for
same-task segments 0.64 with the effector part vs 0.50 without (chance 0.5).

Real footage: the layout part moves with lighting, clutter and camera moves, and the effector part
needs the colour pointer to work (see ``pipeline.tracking.colour_pointer``); prefer ``dinov2``.
It runs at thousands of images/s on one core.
"""
from __future__ import annotations

import cv2
import numpy as np

from pipeline.embedding import EMBEDDERS
from pipeline.tracking.effector import filled, locate_effector


class LayoutEmbedder:
    pooling = "grid+effector"  # per-cell mean colour (no pooling over space) and the effector's x, y

    def __init__(self, p):
        self.grid = p.grid
        self.effector_weight = float(p.effector_weight)
        self.dim = 3 * p.grid * p.grid + 2
        self.colours = p.effector  # the effector's colour model: [stages.point]'s (EmbedParams.effector)

    def layout(self, frames: np.ndarray) -> np.ndarray:
        g = self.grid
        out = np.empty((len(frames), 3 * g * g), np.float32)  # (T, 3 g^2)
        for i, f in enumerate(frames):
            small = cv2.resize(f, (g, g), interpolation=cv2.INTER_AREA).astype(np.float32) / 255.0  # (g, g, 3)
            lab = cv2.cvtColor(small, cv2.COLOR_RGB2Lab)  # L in [0, 100], a/b in about [-128, 127]
            lab[..., 0] = lab[..., 0] / 50.0 - 1.0
            lab[..., 1:] /= 128.0
            out[i] = lab.reshape(-1)
        return out

    def effector(self, frames: np.ndarray, kind: str) -> np.ndarray:
        """(T, 2) effector position / (W, H), interpolated where not found; zeros if never found."""
        T, H, W = frames.shape[:3]
        xy = filled(locate_effector(frames, kind, self.colours)[0])
        if xy is None:
            return np.zeros((T, 2), np.float32)
        return (xy / np.array([W, H], np.float32)).astype(np.float32)

    def embed(self, frames: np.ndarray, kind: str = "play") -> np.ndarray:
        parts = [self.layout(frames)]
        eff = self.effector(frames, kind) if self.effector_weight > 0 else np.zeros((len(frames), 2), np.float32)
        parts.append(self.effector_weight * eff)
        return np.concatenate(parts, axis=1).astype(np.float32)  # (T, 3 grid^2 + 2)


EMBEDDERS.add("layout", LayoutEmbedder)
