"""segment: play cuts in the pauses (middle frame), short pieces merged not dropped, hand logs
split evenly; end indices exclusive and the windows tile the log."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.stages import segment
from pipeline.stages.segment import merge_short, still_runs
from schemas.artefact import Artefact


def _play(vel: np.ndarray, dt_s: float = 0.2) -> Artefact:
    T = len(vel)
    return Artefact("episode", 1, {"t_ns": (np.arange(T) * dt_s * 1e9).astype(np.int64),
                                   "joint_vel_rad_s": vel.astype(np.float32)}, {"kind": "play"})


def _moving(T, pauses, J=6):
    vel = np.full((T, J), 0.3)
    for a, b in pauses:
        vel[a:b] = 0.001
    return vel


def test_play_cuts_at_pause_middles():
    art = segment.run(segment.SegmentParams(), {"episode": _play(_moving(60, [(18, 21), (40, 44)]))})
    np.testing.assert_array_equal(art.arrays["bounds"], [[0, 19], [19, 42], [42, 60]])
    assert art.meta["method"] == "velocity" and art.meta["epsilon"] == "0.01 rad/s"


def test_short_pieces_are_merged_not_dropped():
    # pauses at 3 (too early: first piece short) and 55 (short tail): both cuts go, nothing is lost
    art = segment.run(segment.SegmentParams(min_len_steps=8), {"episode": _play(_moving(60, [(2, 4), (30, 32), (55, 57)]))})
    b = art.arrays["bounds"]
    np.testing.assert_array_equal(b, [[0, 31], [31, 60]])
    assert b[0, 0] == 0 and b[-1, 1] == 60 and (b[1:, 0] == b[:-1, 1]).all()
    assert merge_short([5, 20, 25, 58], 60, 8) == [20]  # 5: first piece short; 25: piece short; 58: tail
    assert still_runs(np.array([1, 1, 0, 1, 0, 0, 1], bool)) == [(0, 2), (3, 4), (6, 7)]


def test_leading_and_trailing_stillness_is_no_cut():
    art = segment.run(segment.SegmentParams(), {"episode": _play(_moving(30, [(0, 5), (25, 30)]))})
    np.testing.assert_array_equal(art.arrays["bounds"], [[0, 30]])


def test_acceleration_method_and_positions_only():
    T = 60
    pos = np.zeros((T, 3))
    speed = np.where((np.arange(T) >= 20) & (np.arange(T) < 40), 0.0, 0.5)  # constant speed, stop in the middle
    pos[:, 0] = np.cumsum(speed) * 0.2
    ep = Artefact("episode", 1, {"t_ns": (np.arange(T) * 2e8).astype(np.int64), "joint_pos_rad": pos.astype(np.float32)},
                  {"kind": "play"})
    art = segment.run(segment.SegmentParams(), {"episode": ep})  # velocity from positions
    assert art.arrays["bounds"].tolist() == [[0, 29], [29, 60]]  # still run [20, 39) (central differences)
    acc = segment.run(segment.SegmentParams(method="acceleration", min_len_steps=3), {"episode": ep})
    assert acc.meta["epsilon"] == "0.03 rad/s^2" and acc.arrays["bounds"][-1, 1] == T


def test_hand_even_split():
    ep = Artefact("episode", 1, {"t_ns": np.arange(10, dtype=np.int64)}, {"kind": "hand", "n_subtasks": 3})
    art = segment.run(segment.SegmentParams(), {"episode": ep})
    np.testing.assert_array_equal(art.arrays["bounds"], [[0, 3], [3, 7], [7, 10]])
    ep.meta["n_subtasks"] = None
    assert segment.run(segment.SegmentParams(default_subtasks=2), {"episode": ep}).arrays["bounds"].tolist() == [[0, 5], [5, 10]]
    ep.meta["n_subtasks"] = 11
    with pytest.raises(StageError, match="n_subtasks"):
        segment.run(segment.SegmentParams(), {"episode": ep})


def _hand_track(speeds_px: list[float]) -> Artefact:
    """A hand track moving right at the given per-frame speeds (px/frame), wiggling in y."""
    x = np.concatenate([[10.0], 10.0 + np.cumsum(speeds_px)])
    y = 50 + 0.2 * np.sin(np.arange(len(x)))
    return Artefact("track", 1, {"xy_px": np.stack([x, y], 1)}, {"kind": "hand"})


def test_hand_cut_where_the_hand_slows():
    # three moves of 12 frames, the hand slowing to ~0.2-0.4 px/frame (not stopping) at frames 13 and 26
    bell = list(np.sin(np.linspace(0.05, np.pi - 0.05, 13)) * 4.0)
    T = 3 * 13 + 1
    ep = Artefact("episode", 1, {"t_ns": np.arange(T, dtype=np.int64)}, {"kind": "hand", "n_subtasks": 3})
    tr = _hand_track(bell * 3)
    art = segment.run(segment.SegmentParams(), {"episode": ep, "track": tr})
    assert art.meta["method"] == "pauses" and art.meta["n_subtasks"] == 3
    cuts = art.arrays["bounds"][1:, 0].tolist()
    assert len(cuts) == 2 and abs(cuts[0] - 13) <= 1 and abs(cuts[1] - 26) <= 1
    ep.meta["n_subtasks"] = None  # no hint: every slow minimum is a cut
    assert segment.run(segment.SegmentParams(), {"episode": ep, "track": tr}).arrays["bounds"][1:, 0].tolist() == cuts
    ep.meta["n_subtasks"] = 2  # the hint caps the cuts at n - 1, the slowest kept
    assert len(segment.run(segment.SegmentParams(), {"episode": ep, "track": tr}).arrays["bounds"]) == 2
    ep.meta["n_subtasks"] = 1
    assert len(segment.run(segment.SegmentParams(), {"episode": ep, "track": tr}).arrays["bounds"]) == 1
    ep.meta["n_subtasks"] = 3  # the paper's even split stays reachable
    even = segment.run(segment.SegmentParams(hand_method="even"), {"episode": ep, "track": tr})
    assert even.meta["method"] == "even" and even.arrays["bounds"][1:, 0].tolist() == [13, 27]
    steady = _hand_track([3.0] * (T - 1))  # constant speed: no pause, no cut without a hint
    ep.meta["n_subtasks"] = None
    assert len(segment.run(segment.SegmentParams(), {"episode": ep, "track": steady}).arrays["bounds"]) == 1


def test_bad_inputs_and_params():
    ep = Artefact("episode", 1, {"t_ns": np.arange(5, dtype=np.int64)}, {"kind": "play"})
    with pytest.raises(StageError, match="joint"):
        segment.run(segment.SegmentParams(), {"episode": ep})
    for bad, match in (({"eps_vel_rad_s": 0}, "eps_vel_rad_s"), ({"min_len_steps": 0}, "min_len_steps"),
                       ({"method": "jerk"}, "method"), ({"hand_method": "stripes"}, "hand_method"),
                       ({"hand_slow_frac": 0}, "hand_slow_frac"), ({"hand_min_len_steps": 0}, "hand_min_len_steps")):
        with pytest.raises(ConfigError, match=match):
            build(segment.SegmentParams, bad)
