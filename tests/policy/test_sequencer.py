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
