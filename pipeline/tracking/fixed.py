"""``fixed`` pointer: a configured pixel at a configured frame (e.g. the robot's home pose)."""
from __future__ import annotations

import numpy as np

from pipeline.tracking import PIXEL_CENTRE, POINTERS, Located, PointerError


class FixedPointer:
    def __init__(self, p):
        self.p = p

    def locate(self, frames: np.ndarray, frame: int, kind: str) -> Located:
        T, H, W = frames.shape[:3]
        x, y = self.p.fixed_xy_px  # image-extent convention (centre of pixel i at i + 0.5)
        if not (0 <= x <= W and 0 <= y <= H):
            raise PointerError(f"fixed_xy_px {self.p.fixed_xy_px} is outside the {W}x{H} image. "
                               f"Fix: set stages.point.fixed_xy_px inside [0, {W}] x [0, {H}]")
        return Located(frame, float(x) - PIXEL_CENTRE, float(y) - PIXEL_CENTRE, None, "fixed")


POINTERS.add("fixed", FixedPointer)
