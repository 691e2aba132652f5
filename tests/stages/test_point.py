"""point: the middle frame by default, the fixed backend, bad params and bad episodes."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.stages import point
from pipeline.tracking import PointerError
from schemas.artefact import Artefact
from pipeline.tracking.synthetic import episode


def test_colour_point_at_the_middle_frame():
    ep, gt, _ = episode("play", T=31)
    pt = point.run(point.PointParams(), {"episode": ep})
    assert pt.schema == "point" and pt.meta["frame"] == 15 and pt.meta["camera"] == "external"
    assert np.hypot(pt.meta["x_px"] - gt[15, 0], pt.meta["y_px"] - gt[15, 1]) < 0.8
    assert pt.meta["appearance"]["centre"] == "centroid"


def test_hand_point_is_the_palm():
    ep, gt, _ = episode("hand", T=11, seed=3)
    pt = point.run(point.PointParams(), {"episode": ep})
    assert pt.meta["frame"] == 5 and np.hypot(pt.meta["x_px"] - gt[5, 0], pt.meta["y_px"] - gt[5, 1]) < 1.0


def test_fixed_point():
    ep, _, _ = episode("play", T=6)
    pt = point.run(point.PointParams(backend="fixed", frame=2, fixed_xy_px=(10.5, 20.25)), {"episode": ep})
    assert (pt.meta["frame"], pt.meta["x_px"], pt.meta["y_px"]) == (2, 10.5, 20.25)
    with pytest.raises(PointerError, match="outside"):
        point.run(point.PointParams(backend="fixed", fixed_xy_px=(500.0, 1.0)), {"episode": ep})


@pytest.mark.parametrize("bad, match", [({"backend": "sam"}, "backend must be one of"), ({"frame": -3}, "frame"),
                                        ({"play_tol": 0}, "play_tol"), ({"hand_gain": [2, 1]}, "hand_gain"),
                                        ({"play_rgb": [2, 0, 0]}, "play_rgb"), ({"colour": 1}, "unknown key")])
def test_bad_params_are_quoted(bad, match):
    with pytest.raises(ConfigError, match=match):
        build(point.PointParams, bad)


def test_bad_episode():
    ep = Artefact("episode", 1, {"t_ns": np.zeros(3, np.int64)}, {"kind": "play", "cameras": []})
    with pytest.raises(StageError, match="frames"):
        point.run(point.PointParams(), {"episode": ep})
    ep2, _, _ = episode("play", T=4)
    with pytest.raises(StageError, match="no camera 'wrist'"):
        point.run(point.PointParams(camera="wrist"), {"episode": ep2})
    ep2.meta["kind"] = "dog"
    with pytest.raises(StageError, match="kind"):
        point.run(point.PointParams(), {"episode": ep2})
