"""The layout of the ``touch`` stage's features, read by retrieval, the goal cue and the touch stage.

One sub-trajectory's (D,) features are two windows' colour histograms (``objects.touched_histograms``),
concatenated: the wide window at the tracked point, D0 = 2 N_HUE + 1 bins, then the narrow window at
the effector's tip, times sqrt(tip_weight) (absent without a tip window, D = D0).
"""
from __future__ import annotations

import numpy as np

from pipeline.embedding.objects import N_HUE


def split(hist: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(..., D) touch features -> the wide window's (..., D0) and the tip window's (..., D - D0) part
    (times sqrt(tip_weight); empty without a tip window). D0 = 2 N_HUE + 1."""
    d0 = 2 * N_HUE + 1
    return hist[..., :d0], hist[..., d0:]


def tip_colour(hist: np.ndarray, tip_weight: float) -> int | None:
    """One sub-trajectory's (D,) touch features -> the colour bin (``objects.colour_bins``) its tip window
    holds most, or None where it holds (almost) no object colour: a norm under half a full window's,
    sqrt(tip_weight) (``window_histogram`` adds 1e-6 to the norm, so such a window comes out near 0)."""
    tip = split(hist)[1]
    if not tip.size or np.linalg.norm(tip) < 0.5 * np.sqrt(tip_weight):
        return None
    return int(np.argmax(tip))
