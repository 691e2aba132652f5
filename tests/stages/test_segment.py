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


def test_bad_inputs_and_params():
    ep = Artefact("episode", 1, {"t_ns": np.arange(5, dtype=np.int64)}, {"kind": "play"})
    with pytest.raises(StageError, match="joint"):
        segment.run(segment.SegmentParams(), {"episode": ep})
    for bad, match in (({"eps_vel_rad_s": 0}, "eps_vel_rad_s"), ({"min_len_steps": 0}, "min_len_steps"),
                       ({"method": "jerk"}, "method")):
        with pytest.raises(ConfigError, match=match):
            build(segment.SegmentParams, bad)
