"""Stage ``paths``: each sub-trajectory as relative 2D motion, a difference ALONG TIME.

p_t = (x[t+1] - x[t], y[t+1] - y[t]) / (W, H) for t in [start, end - 1): a segment of n frames
gives n - 1 steps. (The public HAND code differenced across the x/y axis, giving y - x; the test
``test_paths_is_temporal_difference`` pins this version.)
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import PATHS


@dataclass(frozen=True)
class PathsParams:
    pass  # nothing to choose: the normalisation is the image size, by definition


def relative(xy_px: np.ndarray, width: int, height: int) -> np.ndarray:
    """(n, 2) px -> (n - 1, 2) normalised steps along time."""
    return (np.diff(xy_px.astype(np.float64), axis=0) / np.array([width, height], np.float64)).astype(np.float32)


def run(p: PathsParams, inputs) -> Artefact:
    tr, seg = inputs["track"], inputs["segment"]
    xy = tr.arrays["xy_px"]  # (T, 2) px, filled
    bounds = seg.arrays["bounds"].astype(np.int64)  # (S, 2) [start, end)
    W, H = int(tr.meta["width"]), int(tr.meta["height"])
    T = len(xy)
    if bounds.size and (bounds[0, 0] != 0 or bounds[-1, 1] != T or (bounds[1:, 0] != bounds[:-1, 1]).any()):
        raise StageError(f"segment bounds {bounds.tolist()[:4]}... do not tile the {T}-frame track. "
                         f"Fix: re-run segment and track on the same episode")
    parts = [relative(xy[a:b], W, H) for a, b in bounds]
    offsets = np.concatenate([[0], np.cumsum([len(r) for r in parts])]).astype(np.int64)  # (S+1,)
    rel = np.concatenate(parts) if parts else np.zeros((0, 2), np.float32)  # (N, 2)
    return PATHS.artefact({"rel_xy": rel.astype(np.float32), "offsets": offsets, "bounds": bounds}, {
        "normalised_by": [W, H], "kind": tr.meta.get("kind"), "camera": tr.meta.get("camera"),
    })


STAGE = STAGES.add(Stage("paths", 1, PathsParams, PATHS, run, doc=__doc__.splitlines()[0]))
