"""paths: p_t = (x[t+1] - x[t], y[t+1] - y[t]) / (W, H) -- a difference along TIME, per segment."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.stages import paths
from schemas.artefact import Artefact


def _inputs(xy, bounds, w=100, h=50):
    tr = Artefact("track", 1, {"xy_px": np.asarray(xy, np.float32), "visible": np.ones(len(xy), bool)},
                  {"width": w, "height": h, "kind": "play", "camera": "external"})
    seg = Artefact("segment", 1, {"bounds": np.asarray(bounds, np.int64)}, {})
    return {"track": tr, "segment": seg}


def test_paths_is_temporal_difference():
    xy = [[10, 1], [13, 5], [19, 6], [20, 20], [30, 0]]  # x and y differ, so y - x would not match
    art = paths.run(paths.PathsParams(), _inputs(xy, [[0, 3], [3, 5]]))
    rel, off = art.arrays["rel_xy"], art.arrays["offsets"]
    np.testing.assert_array_equal(off, [0, 2, 3])  # a segment of n frames gives n - 1 steps
    np.testing.assert_allclose(rel[off[0]:off[1]], [[3 / 100, 4 / 50], [6 / 100, 1 / 50]])
    np.testing.assert_allclose(rel[off[1]:off[2]], [[10 / 100, -20 / 50]])  # no step across the boundary
    wrong = np.diff(np.asarray(xy, float), axis=1)  # the public code's x/y-axis difference
    assert not np.allclose(rel[:2, 0], wrong[:2, 0] / 100)
    assert art.meta["normalised_by"] == [100, 50]


def test_bounds_must_tile_the_track():
    with pytest.raises(StageError, match="tile"):
        paths.run(paths.PathsParams(), _inputs(np.zeros((5, 2)), [[0, 3], [4, 5]]))
