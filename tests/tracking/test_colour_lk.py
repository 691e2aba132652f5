"""The offline pointer and LK tracker on synthetic videos with known ground truth."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.stages import point, track
from pipeline.tracking import PointerError
from pipeline.tracking.colour import blob_centre, similarity
from pipeline.tracking.colour_pointer import moving_blob
from pipeline.tracking.fill import fill_lost
from pipeline.tracking.synthetic import episode


def _run(kind, T=40, occlude=None, seed=0, **track_kw):
    ep, gt, vis = episode(kind, T=T, occlude=occlude, seed=seed)
    pt = point.run(point.PointParams(), {"episode": ep})
    tr = track.run(track.TrackParams(**track_kw), {"episode": ep, "point": pt})
    return ep, gt, vis, pt, tr


@pytest.mark.parametrize("kind", ["play", "hand"])
def test_two_way_track_from_middle_is_subpixel(kind):
    ep, gt, vis, pt, tr = _run(kind)
    assert pt.meta["frame"] == 20  # the middle frame, not the first
    err = np.linalg.norm(tr.arrays["xy_px"] - gt, axis=1)
    assert np.median(err) < 1.0 and err.max() < 2.0  # both halves: forward and backward
    assert err[:20].max() < 2.0 and err[20:].max() < 2.0
    assert tr.arrays["visible"].mean() >= 0.9  # a 13 px jump may lose one frame, re-acquired at once


def test_occlusion_is_marked_filled_and_reacquired():
    ep, gt, vis, pt, tr = _run("play", occlude=(8, 13))
    v = tr.arrays["visible"]
    assert not v[8:13].any() and v[:8].all() and v[13:].all()  # lost, then re-acquired before the start
    xy = tr.arrays["xy_px"]
    for t in range(8, 13):  # filled by linear interpolation between frames 7 and 13
        a = (t - 7) / 6
        np.testing.assert_allclose(xy[t], (1 - a) * xy[7] + a * xy[13], atol=1e-4)
    err = np.linalg.norm(xy - gt, axis=1)[vis]
    assert np.median(err) < 1.0


@pytest.mark.parametrize("snap", ["template", "none"])
def test_generic_snaps_follow_the_marker(snap):
    _, gt, _, _, tr = _run("play", T=24, snap=snap)
    err = np.linalg.norm(tr.arrays["xy_px"] - gt, axis=1)
    assert np.median(err) < 2.0


def test_fill_holds_ends_and_interpolates():
    xy = np.array([[np.nan, np.nan], [2, 4], [0, 0], [6, 8], [9, 9]], np.float32)
    vis = np.array([False, True, False, True, False])
    out = fill_lost(xy, vis)
    np.testing.assert_allclose(out, [[2, 4], [2, 4], [4, 6], [6, 8], [6, 8]])
    with pytest.raises(ValueError):
        fill_lost(xy, np.zeros(5, bool))


def test_similarity_models_clipped_shading():
    target = (0.9, 0.7, 0.55)
    img = np.array([[[255, 239, 188], [192, 150, 118], [114, 89, 51], [255, 255, 255]]], np.uint8)
    w = similarity(img, target, 0.12, (0.7, 1.5))[0]
    assert w[0] > 0 and w[1] > 0  # the over-exposed top face and the shaded side both match
    assert w[2] == 0 and w[3] == 0  # dim wood and white do not


def test_blob_centre_nearest_and_radius():
    w = np.zeros((20, 20), np.float32)
    w[2:5, 2:5] = 1
    w[12:18, 12:18] = 1
    assert blob_centre(w)[:2] == pytest.approx((14.5, 14.5))  # the largest
    assert blob_centre(w, near=(3, 3), radius_px=2)[:2] == pytest.approx((3, 3))
    assert blob_centre(w, near=(9, 3), radius_px=2) is None


def test_pointer_fails_clearly_or_falls_back_to_motion():
    ep, gt, _ = episode("play", T=20)
    blank = ep.arrays["frames/external"].copy()
    blank[..., :] = blank.mean(axis=(1, 2), keepdims=True).astype(np.uint8)  # no marker, nothing moves
    ep.arrays["frames/external"] = blank
    with pytest.raises(PointerError, match="no play target"):
        point.run(point.PointParams(fallback="fail"), {"episode": ep})
    with pytest.raises(PointerError, match="no moving blob"):
        point.run(point.PointParams(), {"episode": ep})


def test_moving_blob_finds_a_disc_of_any_colour():
    frames = np.full((9, 32, 32, 3), 90, np.uint8)
    for t in range(9):
        frames[t, 10:15, 3 + 2 * t:8 + 2 * t] = (230, 40, 40)  # a red square moving right
    x, y, _ = moving_blob(frames, 4)
    assert (x, y) == pytest.approx((13.0, 12.0))
