"""touch: per sub-trajectory, the colours at the point its effector went to, read before it got there."""
import numpy as np
import pytest

from dags.graph import GRAPH
from pipeline.embedding.objects import colour_bins
from pipeline.embedding.touch import split, tip_colour
from pipeline.errors import StageError
from pipeline.stages import touch
from schemas.artefact import Artefact
from schemas.layouts import TOUCH

GREEN, RED, ORANGE, GREY = (30, 200, 40), (210, 30, 30), (255, 140, 0), (120, 120, 120)
T, S = 12, 32  # frames, image side (px)
TARGET = np.array([20.0, 24.0])  # px: where the effector goes (low in the image)


def _bin(rgb) -> int:
    return int(colour_bins(np.full((1, 1, 3), rgb, np.uint8))[0, 0])


def _log(object_rgb, object_xy=TARGET, more=(), kind="play"):
    """One sub-trajectory of T frames: the effector (an orange square) moves from the top-left down to
    TARGET, covering the object there from frame 6 on, then lifts a little; ``more``: other
    (rgb, xy) objects. -> episode, track, paths."""
    xy = np.stack([np.linspace(6, TARGET[0], 8).tolist() + [TARGET[0]] * 4,
                   np.linspace(8, TARGET[1], 8).tolist() + [TARGET[1] - 1.0 * k for k in range(4)]], 1)  # (T, 2)
    frames = np.zeros((T, S, S, 3), np.uint8)
    frames[:] = GREY
    for t in range(T):
        for rgb, (ox, oy) in [(object_rgb, tuple(map(int, object_xy))), *more]:
            frames[t, oy - 2:oy + 3, ox - 2:ox + 3] = rgb  # a 5 px object
        ex, ey = map(int, np.round(xy[t]))
        frames[t, ey - 3:ey + 4, ex - 3:ex + 4] = ORANGE  # the effector covers what it touches
    ep = Artefact("episode", 1, {"frames/external": frames}, {"cameras": ["external"], "kind": kind})
    tr = Artefact("track", 1, {"xy_px": xy.astype(np.float32), "visible": np.ones(T, bool)},
                  {"camera": "external", "kind": kind})
    rel = (np.diff(xy, axis=0) / S).astype(np.float32)
    paths = Artefact("paths", 1, {"rel_xy": rel, "offsets": np.array([0, T - 1]), "bounds": np.array([[0, T]])}, {})
    return {"episode": ep, "track": tr, "paths": paths}


WIDE = dict(tip_weight=0.0)  # the wide window alone


def test_the_histogram_holds_the_colour_of_what_the_effector_went_to():
    out = touch.run(touch.TouchParams(sigma_px=8.0, **WIDE), _log(GREEN))
    h = out.arrays["hist"][0]
    assert out.schema == TOUCH.name and out.arrays["hist"].shape == (1, h.size)
    assert int(out.arrays["contact"][0]) == 7  # the lowest image point, in the second half (frames 6-11)
    np.testing.assert_allclose(out.arrays["xy_px"][0], TARGET)
    assert int(np.argmax(h)) == _bin(GREEN)  # read in the first frame: the object shows, not the effector
    assert h[_bin(ORANGE)] < 0.1 * h[_bin(GREEN)]
    red = touch.run(touch.TouchParams(sigma_px=8.0, **WIDE), _log(RED)).arrays["hist"][0]
    assert int(np.argmax(red)) == _bin(RED) and red[_bin(GREEN)] == 0  # control: another object, another bin
    away = touch.run(touch.TouchParams(sigma_px=4.0, **WIDE), _log(GREEN, object_xy=(6.0, 26.0))).arrays["hist"][0]
    assert away[_bin(GREEN)] < 0.2 * h[_bin(GREEN)]  # control: a green object elsewhere counts for little


def test_the_tip_window_reads_the_object_at_the_effectors_tip_not_at_its_tracked_point():
    # green 4 px below the tracked contact point, red 4 px above (image 32 px: an offset of 16 px at
    # 128 px is 4 px here), like a gripper whose marker sits above its fingers
    log = _log(GREEN, (20, 28), more=[(RED, (20, 20))])
    D0 = touch.run(touch.TouchParams(**WIDE), log).arrays["hist"].shape[1]
    tip = lambda **kw: touch.run(touch.TouchParams(**{"tip_sigma_px": 4.0, "tip_weight": 1.0, **kw}), log)  # noqa: E731
    down = tip(play_tip_offset_px=(0.0, 16.0))
    h = down.arrays["hist"][0]
    assert h.shape == (2 * D0,) and down.meta["tip_offset_px"] == [0.0, 16.0]
    assert int(np.argmax(h[D0:])) == _bin(GREEN) and h[D0 + _bin(RED)] < 0.1 * h[D0 + _bin(GREEN)]
    up = tip(play_tip_offset_px=(0.0, -16.0)).arrays["hist"][0]  # control: the other way, the other block
    assert int(np.argmax(up[D0:])) == _bin(RED)
    np.testing.assert_array_equal(up[:D0], h[:D0])  # the wide window does not move
    wide, tip_part = split(h)
    np.testing.assert_array_equal(wide, h[:D0])
    np.testing.assert_array_equal(tip_part, h[D0:])
    assert tip_colour(h, 1.0) == _bin(GREEN) and tip_colour(up, 1.0) == _bin(RED)
    assert tip_colour(wide, 1.0) is None  # no tip window, no tip colour
    grey = tip(play_tip_offset_px=(40.0, 0.0)).arrays["hist"][0]  # the tip 10 px right: grey table only
    assert tip_colour(grey, 1.0) is None
    # a hand log takes the hand's offset
    hand = _log(GREEN, (20, 28), more=[(RED, (20, 20))], kind="hand")
    hh = touch.run(touch.TouchParams(tip_sigma_px=4.0, tip_weight=1.0, play_tip_offset_px=(0.0, -16.0),
                                     hand_tip_offset_px=(0.0, 16.0)), hand).arrays["hist"][0]
    assert int(np.argmax(hh[D0:])) == _bin(GREEN)
    # the weight scales the tip part by its square root (a squared distance weighted by tip_weight)
    w4 = tip(play_tip_offset_px=(0.0, 16.0), tip_weight=4.0).arrays["hist"][0]
    np.testing.assert_allclose(w4[D0:], 2.0 * h[D0:], rtol=1e-6)
    with pytest.raises(Exception, match="tip_weight"):
        touch.TouchParams(tip_weight=-1.0)


def _lifted(carry: bool, more=()):
    """A log whose effector lifts 6 px more after frame 8, carrying the block (a pick) or not (a tap);
    ``more``: (rgb, xy) objects that stay."""
    log = _log(GREEN, more=more)
    xy, frames = log["track"].arrays["xy_px"], log["episode"].arrays["frames/external"]
    xy[8:, 1] -= 6.0
    for t in range(8, T):  # redraw from frame 8 on
        frames[t] = GREY
        ex, ey = map(int, np.round(xy[t]))
        bx, by = (ex, ey) if carry else tuple(map(int, TARGET))  # carried: in the effector's grip
        frames[t, by - 2:by + 3, bx - 2:bx + 3] = GREEN
        for rgb, (ox, oy) in more:
            frames[t, oy - 2:oy + 3, ox - 2:ox + 3] = rgb
        frames[t, ey - 3:ey + 4, ex - 3:ex + 4] = ORANGE
    return log


def test_moved_tells_an_object_taken_away_from_one_left_where_it_was():
    p = touch.TouchParams(moved_sigma_px=6.0, play_tip_offset_px=(0.0, 0.0), **WIDE)
    tapped = touch.run(p, _lifted(carry=False))
    assert tapped.arrays["moved"].shape == (1,) and tapped.arrays["moved"].dtype == np.float32
    assert float(tapped.arrays["moved"][0]) < 0.05  # the block still shows at the touch point
    picked = touch.run(p, _lifted(carry=True)).arrays["moved"]
    assert float(picked[0]) > 0.5  # the spot is table now: its colours changed
    assert tapped.meta["moved_sigma_px"] == 6.0
    assert tapped.arrays["left"].tolist() == [-1]  # no tip window, no tip colour: no left


def test_left_is_the_object_taken_from_beside_a_tip_that_stayed():
    """A push from the side: the tip lands on a red thing that stays; the green block beside it leaves."""
    p = touch.TouchParams(moved_sigma_px=12.0, tip_sigma_px=4.0, tip_weight=1.0, play_tip_offset_px=(12.0, 0.0))
    beside = [(RED, (24, 24))]  # 4 px right of the green block at TARGET; the tip point 3 px right of TARGET
    out = touch.run(p, _lifted(carry=True, more=beside))
    assert tip_colour(out.arrays["hist"][0], 1.0) == _bin(RED)  # the tip colour is the red thing
    assert out.arrays["left"].tolist() == [_bin(GREEN)]  # what left is the green block
    stays = touch.run(p, _lifted(carry=False, more=beside))
    assert stays.arrays["left"].tolist() == [-1]  # control: nothing left
    with pytest.raises(Exception, match="moved_sigma_px"):
        touch.TouchParams(moved_sigma_px=0)


def test_a_track_that_does_not_match_the_episode_is_refused_with_a_fix():
    log = _log(GREEN)
    tr = log["track"]
    log["track"] = Artefact("track", 1, {**tr.arrays, "xy_px": tr.arrays["xy_px"][:-2]}, tr.meta)
    with pytest.raises(StageError, match="Fix: re-run track and paths"):
        touch.run(touch.TouchParams(), log)
    with pytest.raises(Exception, match="sigma_px"):
        touch.TouchParams(sigma_px=0)


def test_the_graph_feeds_touch_to_the_index_parts_and_to_retrieval():
    nodes = {n.name: n for n in GRAPH}
    assert nodes["touch"].per == "log"  # play and hand logs alike
    assert {i.node for i in nodes["touch"].inputs} == {"ingest", "track", "paths"}
    for name in ("index_part", "retrieve.hand", "retrieve.strap"):
        assert any(i.node == "touch" and i.name == "touch" for i in nodes[name].inputs), name


def test_touch_recording():
    from viz import record

    log = _log(GREEN)
    out = touch.run(touch.TouchParams(), log)
    rrd = record("touch", touch.TouchParams(), log, out, title="touch")
    assert rrd and rrd[:4] == b"RRF2"
