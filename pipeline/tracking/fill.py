"""Fill lost frames of a track (documented in the track artefact's meta ``fill``)."""
from __future__ import annotations

import numpy as np

FILL_DOC = ("linear interpolation in time between the nearest visible frames on either side; "
            "before the first / after the last visible frame the nearest visible position is held")


def fill_lost(xy_px: np.ndarray, visible: np.ndarray) -> np.ndarray:
    """(T, 2) track with NaN/invisible rows -> (T, 2) float32 with every row filled.

    ``visible`` (T,) bool marks trusted rows; other rows are replaced (see FILL_DOC).
    """
    xy = np.asarray(xy_px, np.float64).copy()  # (T, 2) px
    ok = np.asarray(visible, bool) & np.isfinite(xy).all(axis=1)
    if not ok.any():
        raise ValueError("cannot fill a track with no visible frame")
    t = np.arange(len(xy))
    for d in range(2):  # np.interp holds the end values outside the visible range
        xy[:, d] = np.interp(t, t[ok], xy[ok, d])
    return xy.astype(np.float32)
