"""``colour`` pointer (offline default): the target-coloured blob near the middle frame.

In the simulated kitchen the gripper carries a bright-orange sphere marker and the hand is
skin-coloured (``sim/appearance.py``; the values are copied into ``PointParams``, never imported).
The query frame is the middle one, or, where the target is hidden or partly hidden there, the
frame nearest the middle (within ``search_frames``) where its blob is at least half the largest
blob seen in that window. Play: the marker's centroid under the ``hue`` model. Hand: the centre of
the lit back of the palm (``bright``) under the ``gain`` model. No blob: ``fallback = "motion"``
takes the largest moving blob (a moving effector over a still scene), else a PointerError.

Real footage: a coloured marker on the gripper (tape, a printed ball) works once ``play_rgb`` and
the hue window are set from a photo of it; the gripper alone has no unique colour, so use
``backend = "molmo"`` (or ``"fixed"``) with ``track.snap = "template"``. Bare hands work less
reliably: set ``hand_rgb``/``hand_gain`` from the footage, keep the background free of skin-like
colours (wood, cardboard), and expect the ``bright`` face to be the back of the hand only under
overhead light; otherwise use molmo.
"""
from __future__ import annotations

import numpy as np

from pipeline.tracking import POINTERS, Located, PointerError
from pipeline.tracking.colour import blob_centre, weights
from pipeline.tracking.effector import EffectorColours


class ColourPointer:
    """Offline default pointer: the target-coloured blob at the query frame (searching outward)."""

    def __init__(self, p):
        self.p = p

    def appearance(self, kind: str) -> dict:
        """The effector's colour model (``effector.EffectorColours``); for the hand with the point's offset."""
        app = EffectorColours.of(self.p).appearance(kind)
        if kind != "play":
            app["offset_px"] = list(self.p.hand_offset_px)
        return app

    def locate(self, frames: np.ndarray, frame: int, kind: str) -> Located:
        app = self.appearance(kind)
        T = len(frames)
        # middle frame first, then frame+1, frame-1, frame+2, ... up to search_frames away
        order = [frame] + [frame + s * k for k in range(1, self.p.search_frames + 1) for s in (1, -1)]
        found = {}  # frame -> (x, y, area): the target in each frame of the search window
        for t in order:
            if 0 <= t < T:
                min_area = self.p.play_min_area_px if kind == "play" else self.p.hand_min_area_px
                f = blob_centre(weights(frames[t], app), app["centre"], min_area_px=min_area,
                                frame=frames[t], flat_tol=app["flat_tol"])
                if f is not None:
                    found[t] = f
        if found:  # the frame nearest the middle where the target is at least half its largest size
            big = max(a for _, _, a in found.values())  # (partly hidden targets are smaller)
            t = next(t for t in order if t in found and found[t][2] >= 0.5 * big)
            x, y, area = found[t]
            dx, dy = app.get("offset_px", (0.0, 0.0))
            x, y = x + dx, y + dy
            return Located(t, x, y, None, f"{kind} colour blob of {area} px ({app['centre']})", app)
        if self.p.fallback == "motion":
            found = moving_blob(frames, frame)
            if found is not None:
                return Located(frame, found[0], found[1], None,
                               f"fallback: no {kind} colour blob; moving blob of {found[2]} px")
        raise PointerError(
            f"no {kind} target of colour {app['rgb']} ({app['model']} model) within {self.p.search_frames} "
            f"frames of frame {frame}{' and no moving blob' if self.p.fallback == 'motion' else ''}. "
            f"Fix: check stages.point.{kind}_rgb and its tolerances, raise search_frames, or use backend "
            f"'fixed' or 'molmo'"
        )


def moving_blob(frames: np.ndarray, frame: int) -> tuple[float, float, int] | None:
    """Fallback: the largest blob where ``frames[frame]`` differs from the median frame (the static
    background) -- a moving effector in front of a still scene. None when nothing moves."""
    step = max(1, len(frames) // 32)
    background = np.median(frames[::step].astype(np.float32), axis=0)  # (H, W, 3)
    diff = np.linalg.norm(frames[frame].astype(np.float32) - background, axis=2) / 255.0  # (H, W)
    if diff.max() < 0.15:
        return None
    w = (diff > 0.5 * diff.max()).astype(np.float32)
    return blob_centre(w, "centroid", min_area_px=3)


POINTERS.add("colour", ColourPointer)
