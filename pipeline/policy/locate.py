"""Where a colour is in a frame: the goal cue's locator, shared by the cue (``goal``) and the
sequencer that watches the cue's object (``sequencer``). Numpy and OpenCV only."""
from __future__ import annotations

import cv2
import numpy as np

from pipeline.errors import StageError

MIN_PIECE_PX = 3  # a piece of a colour smaller than this (a highlight, an edge) is not an object


def colour_centroid(frame: np.ndarray, colour_bin: int, near: np.ndarray | None = None) -> np.ndarray | None:
    """(H, W, 3) uint8, an ``objects.colour_bins`` bin -> (2,) float32 its pixels' centroid (x, y) / size,
    or None when the frame has none of it.

    ``near`` (2,) (x, y) / size: only the connected piece of that colour nearest the point (by its
    nearest pixel; pieces under ``MIN_PIECE_PX`` count only where there is no other). One colour
    can be several objects: in the sim kitchen white is the microwave's body and the stove's knob,
    and their joint centroid is a point between the two (docs/findings/close.md)."""
    return colour_piece(frame, colour_bin, near)[0]


def colour_piece(frame: np.ndarray, colour_bin: int, near: np.ndarray | None = None) -> tuple[np.ndarray | None, int]:
    """``colour_centroid`` and the pixel count it is the centroid of: (None, 0) where the colour is absent."""
    from pipeline.embedding.objects import colour_bins

    mask = colour_bins(frame) == colour_bin
    ys, xs = np.nonzero(mask)
    if not len(xs):
        return None, 0
    h, w = frame.shape[:2]
    if near is not None:
        n, lab = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
        piece = lab[ys, xs]  # (M,) piece 1..n-1 of each pixel
        dist = np.full(n, np.inf)
        np.minimum.at(dist, piece, np.hypot(xs + 0.5 - near[0] * w, ys + 0.5 - near[1] * h))
        area = np.bincount(piece, minlength=n)
        dist[(area < MIN_PIECE_PX) & (area.max() >= MIN_PIECE_PX)] = np.inf
        keep = piece == int(np.argmin(dist))
        ys, xs = ys[keep], xs[keep]
    return np.array([(xs.mean() + 0.5) / w, (ys.mean() + 0.5) / h], np.float32), int(len(xs))


def jpeg_round_trip(frame: np.ndarray, quality: int) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> the same frame encoded as JPEG at ``quality`` (1-100) and decoded, as a
    log's compressed images come back; ``quality`` 0 returns ``frame`` itself."""
    if not quality:
        return frame
    ok, buf = cv2.imencode(".jpg", np.ascontiguousarray(frame[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, int(quality)])
    if not ok:
        raise StageError(f"goal cue: could not JPEG-encode a {frame.shape} frame. Fix: pass (H, W, 3) uint8 RGB")
    return cv2.imdecode(buf, cv2.IMREAD_COLOR)[..., ::-1]
