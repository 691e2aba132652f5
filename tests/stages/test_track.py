"""track: output layout, the point's pixel convention carried through, bad query points."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.stages import point, track
from schemas.artefact import Artefact
from pipeline.tracking.synthetic import episode


def test_track_layout_and_meta():
    ep, gt, _ = episode("play", T=16)
    pt = point.run(point.PointParams(), {"episode": ep})
    tr = track.run(track.TrackParams(), {"episode": ep, "point": pt})
    assert tr.arrays["xy_px"].shape == (16, 2) and tr.arrays["xy_px"].dtype == np.float32
    assert tr.arrays["visible"].dtype == bool and tr.meta["query_frame"] == 8
    np.testing.assert_allclose(tr.arrays["xy_px"][8], [pt.meta["x_px"], pt.meta["y_px"]], atol=1e-4)
    assert "interpolation" in tr.meta["fill"] and tr.meta["kind"] == "play"
    Artefact.from_bytes(tr.to_bytes())  # serialisable (no NaN, JSON meta)


def test_query_outside_the_episode_is_an_error():
    ep, _, _ = episode("play", T=5)
    pt = Artefact("point", 1, {}, {"frame": 9, "x_px": 3.0, "y_px": 3.0, "camera": "external"})
    with pytest.raises(StageError, match="outside"):
        track.run(track.TrackParams(), {"episode": ep, "point": pt})
    pt.meta.update(frame=1, x_px=-4.0)
    with pytest.raises(StageError, match="re-run the point stage"):
        track.run(track.TrackParams(), {"episode": ep, "point": pt})


@pytest.mark.parametrize("bad, match", [({"backend": "raft"}, "backend"), ({"win_px": 4}, "win_px"),
                                        ({"fb_max_px": 0}, "fb_max_px"), ({"snap": "magic"}, "snap"),
                                        ({"colour_gain": [0, 1]}, "colour_gain")])
def test_bad_params_are_quoted(bad, match):
    with pytest.raises(ConfigError, match=match):
        build(track.TrackParams, bad)


def test_hand_offset_calibration_moves_point_and_track_alike():
    ep, _, _ = episode("hand", T=9, seed=2)
    runs = []
    for off in ((0.0, 0.0), (-1.5, 0.5)):
        pt = point.run(point.PointParams(hand_offset_px=off), {"episode": ep})
        runs.append((pt, track.run(track.TrackParams(), {"episode": ep, "point": pt})))
    (p0, t0), (p1, t1) = runs
    assert (p1.meta["x_px"] - p0.meta["x_px"], p1.meta["y_px"] - p0.meta["y_px"]) == pytest.approx((-1.5, 0.5))
    np.testing.assert_allclose(t1.arrays["xy_px"] - t0.arrays["xy_px"], np.tile([-1.5, 0.5], (9, 1)), atol=1e-4)
