"""The subtask sequencer (issue 27): when a long-horizon demo's cue moves to the next sub-trajectory,
from the arm's joint velocities alone."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.policy.goal import GOAL_KEY, GoalEnv
from pipeline.policy.sequencer import PauseRule, PauseSequencer, make_sequencer, sequencer_spec


def _obs(speed: float) -> dict:
    v = np.zeros(8, np.float32)
    v[0] = speed
    v[7] = 5.0  # a finger moving fast: not the arm, so it never keeps the arm from counting as still
    return {"joint_vel_rad_s": v}


def _run(seq: PauseSequencer, speeds) -> list[int]:
    return [seq.step(_obs(s)) for s in speeds]


def test_a_pause_after_min_steps_moves_on_and_the_last_subtask_stays():
    seq = PauseSequencer(3, PauseRule(still_speed_rad_s=0.05, still_steps=2, min_steps=4))
    moving, still = [0.3] * 5, [0.0] * 2
    ks = _run(seq, moving + still + moving + still + moving + still)
    assert ks[:6] == [0] * 6 and ks[6] == 1  # the second still step ends subtask 0
    assert ks[13] == 2 and ks[-1] == 2  # ... then subtask 1; there is no subtask 3
    assert seq.switched_at == [7, 14]


def test_no_move_before_min_steps_nor_on_one_still_step():
    seq = PauseSequencer(2, PauseRule(still_steps=2, min_steps=6))
    assert set(_run(seq, [0.0] * 5)) == {0}  # still from the reset: too early
    seq.reset()
    assert set(_run(seq, [0.3] * 8 + [0.0, 0.3] * 4)) == {0}  # a grasp's single still step is no pause
    assert seq.switched_at == []


def test_the_sequencer_needs_joint_velocities_and_valid_rules():
    with pytest.raises(StageError, match="joint_vel_rad_s.*Fix"):
        PauseSequencer(2).step({"joint_pos_rad": np.zeros(8)})
    with pytest.raises(Exception, match="still_speed_rad_s must be > 0"):
        PauseRule(still_speed_rad_s=0)
    assert make_sequencer(None, 3) is None and make_sequencer({"kind": "none"}, 3) is None
    back = make_sequencer(sequencer_spec("pause", PauseRule(min_steps=3)), 4)
    assert isinstance(back, PauseSequencer) and back.rule.min_steps == 3 and back.n == 4
    with pytest.raises(StageError, match="not one of"):
        make_sequencer({"kind": "oracle"}, 2)


class _Env:
    """Two coloured squares, red then green; the arm moves unless told to hold (action[0] == 0)."""

    def __init__(self):
        f = np.zeros((32, 32, 3), np.uint8)
        f[2:6, 2:6] = (255, 0, 0)
        f[26:30, 26:30] = (0, 255, 0)
        self.frame = f

    def _obs(self, speed):
        return {"frames": {"external": self.frame}, "joint_pos_rad": np.zeros(8, np.float32), **_obs(speed)}

    def reset(self, task, seed):
        return self._obs(0.0)

    def step(self, a):
        return self._obs(float(a[0]))

    def success(self):
        return False

    def progress(self):
        return 0.0


def test_goal_env_moves_the_cue_to_the_next_subgoal_when_the_arm_pauses():
    from pipeline.embedding.objects import colour_bins

    env = _Env()
    red, green = int(colour_bins(env.frame)[3, 3]), int(colour_bins(env.frame)[27, 27])
    subgoals = [{"colour_bin": red}, {"colour_bin": green}]
    genv = GoalEnv(env, red, "external", subgoals=subgoals, sequencer=PauseSequencer(2, PauseRule(min_steps=3)))
    first = genv.reset("cook", 0)[GOAL_KEY]
    assert first[0] < 0.25 and first[1] < 0.25  # the red square's centroid
    for a in [0.3] * 4 + [0.0, 0.0]:
        cue = genv.step(np.array([a, 0, 0, 0]))[GOAL_KEY]
    assert cue[0] > 0.75 and cue[1] > 0.75 and genv.switched_at() == [6]  # now the green one
    assert len(genv.cues) == 2
    genv.reset("cook", 1)
    assert genv.switched_at() == [] and genv.k == 0  # every episode starts on the first subgoal
    plain = GoalEnv(env, red, "external")
    plain.reset("cook", 0)
    assert plain.switched_at() == [] and plain.step(np.zeros(4))[GOAL_KEY][0] < 0.25  # no sequencer: one cue


def test_goal_vote_params_default_to_the_calibrated_rule():
    from pipeline.stages.goal_vote import GoalVoteParams

    assert GoalVoteParams().rule() == PauseRule()


def _square_frame(x0: int) -> np.ndarray:
    """A 32 px frame with a 4 px red square whose left edge is at column ``x0``."""
    f = np.zeros((32, 32, 3), np.uint8)
    f[14:18, x0:x0 + 4] = (255, 0, 0)
    return f


def test_moved_waits_for_the_subtasks_object_to_move_then_for_the_pause():
    """"moved": a pause before the object moved is a hesitation, not the subtask's end."""
    from pipeline.embedding.objects import colour_bins
    from pipeline.policy.sequencer import MovedSequencer

    red = int(colour_bins(_square_frame(2))[15, 3])
    seq = MovedSequencer(2, PauseRule(still_steps=2, min_steps=2), [{"colour_bin": red}, {"colour_bin": red}],
                         "external", moved_frac=0.1)
    obs = lambda x0, speed: {**_obs(speed), "frames": {"external": _square_frame(x0)}}  # noqa: E731
    ks = [seq.step(obs(2, s)) for s in [0.3] * 3 + [0.0] * 4]  # paused, the object where it was
    assert set(ks) == {0} and seq.shift == 0.0
    ks = [seq.step(obs(x, 0.3)) for x in (3, 4, 5)]  # pushed 3 px: 0.094 of the width, under 0.1
    assert set(ks) == {0} and abs(seq.shift - 3 / 32) < 1e-6
    ks = [seq.step(obs(6, s)) for s in (0.3, 0.0, 0.0)]  # 4 px (0.125), then the pause ends it
    assert ks == [0, 0, 1] and seq.switched_at == [13]  # 7 + 3 + 3 steps
    assert seq.shift == 0.0 and seq.start is None  # the next subtask watches its own object afresh


def test_moved_falls_back_to_the_pause_while_the_colour_is_not_in_view_and_needs_the_camera():
    from pipeline.policy.sequencer import MovedSequencer

    seq = MovedSequencer(2, PauseRule(still_steps=2, min_steps=2), [{"colour_bin": 7}, {"colour_bin": 7}],
                         "external", moved_frac=0.1)
    blank = {"external": np.zeros((32, 32, 3), np.uint8)}
    assert [seq.step({**_obs(s), "frames": blank}) for s in (0.3, 0.3, 0.0, 0.0)] == [0, 0, 0, 1]
    with pytest.raises(StageError, match="camera 'external'.*Fix"):
        seq.step(_obs(0.0))
    from pipeline.embedding.objects import colour_bins
    sliver = np.zeros((32, 32, 3), np.uint8)
    sliver[15, 3] = (255, 0, 0)  # one pixel of the colour: an edge, never an object that moves
    red = int(colour_bins(sliver)[15, 3])
    seq = MovedSequencer(2, PauseRule(still_steps=2, min_steps=2), [{"colour_bin": red}] * 2, "external", 0.1)
    assert [seq.step({**_obs(s), "frames": {"external": sliver}}) for s in (0.3, 0.3, 0.0, 0.0)] == [0, 0, 0, 1]
    with pytest.raises(Exception, match="moved_frac must be > 0"):
        MovedSequencer(2, PauseRule(), [{"colour_bin": 7}] * 2, "external", moved_frac=0)


def test_a_moved_spec_round_trips_through_the_cue():
    from pipeline.policy.goal import Cue
    from pipeline.policy.sequencer import MovedSequencer

    spec = sequencer_spec("moved", PauseRule(min_steps=3), 0.2)
    assert spec["moved_frac"] == 0.2 and spec["min_piece_px"] == 3  # recorded: a changed rule re-keys evaluation
    assert "moved_frac" not in sequencer_spec("pause", PauseRule(), 0.2)
    cue = Cue.from_meta({"colour_bin": 3, "subgoals": [{"colour_bin": 3}, {"colour_bin": 5}], "sequencer": spec,
                         "cue_jpeg": 90})
    seq = cue.new_sequencer("over_shoulder")
    assert isinstance(seq, MovedSequencer) and (seq.camera, seq.moved_frac, seq.jpeg_quality) == ("over_shoulder", 0.2, 90)
    assert seq.rule.min_steps == 3 and [g["colour_bin"] for g in seq.subgoals] == [3, 5]
