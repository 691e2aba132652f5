"""Run-time isolation: the policy (torch or the exported file), its goal cue and the rollout loop read
observations only, never sim state. A spy env's ``world`` and ``tracker`` raise while the policy acts;
the evaluate stage runs through it, and a cheating policy (the control) is caught."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.policy import synthetic as synth
from pipeline.policy.envs import ENVS
from pipeline.policy.goal import GoalEnv
from pipeline.policy.observation import OBS_KEYS, observation
from pipeline.policy.rollout import rollout
from pipeline.policy.toyenv import ToyEnv
from pipeline.stages import evaluate


class SimStateRead(AssertionError):
    pass


class SpyEnv(ToyEnv):
    """A toy env with sim state (``world``, ``tracker``) that may be read only outside the policy's turn:
    from the end of reset() or a scoring call until the next step(), the policy is acting."""

    def __init__(self, *a, **kw):
        super().__init__(*a, **kw)
        self.acting, self.scoring_calls = False, 0

    def _guard(self, name):
        if self.acting:
            raise SimStateRead(f"{name} was read while the policy acted")
        return {"secret": "sim state"}

    world = property(lambda self: self._guard("world"))
    tracker = property(lambda self: self._guard("tracker"))

    def reset(self, task, seed):
        self.acting = False
        obs = super().reset(task, seed)
        obs["world"] = self  # a leaky observation: the isolation must drop it
        self.acting = True
        return obs

    def step(self, action):
        self.acting = False
        obs = super().step(action)
        obs["tracker_state"] = {"done": [False]}
        return obs

    def success(self):
        self.scoring_calls += 1
        self.acting = False
        self.world, self.tracker  # scoring may read sim state
        ok = super().success()
        self.acting = True
        return ok


if "spy" not in ENVS:
    ENVS.add("spy", lambda image_size, cameras: SpyEnv(image_size, cameras))


def _params(**kw):
    return evaluate.EvaluateParams(**{"env": "spy", "image_size": 32, "horizon": 10, "trials": 3,
                                      "record_trials": 1, "record_size": 16, **kw})


def test_observation_keeps_sensor_arrays_only_and_read_only():
    raw = {"frames": {"external": np.zeros((4, 4, 3), np.uint8)}, "joint_pos_rad": np.ones(3, np.float32),
           "joint_vel_rad_s": np.zeros(3, np.float32), "target_px": np.array([0.5, 0.5], np.float32),
           "world": object(), "tracker_state": {"done": [True]}}
    seen = observation(raw)
    assert set(seen) == {"frames", "joint_pos_rad", "joint_vel_rad_s", "target_px"} <= set(OBS_KEYS)
    assert not seen["joint_pos_rad"].flags.writeable and not seen["frames"]["external"].flags.writeable
    assert seen["joint_pos_rad"] is not raw["joint_pos_rad"]  # a copy: nothing written back reaches the env
    with pytest.raises(StageError, match="'joint_pos_rad' is a object"):
        observation({**raw, "joint_pos_rad": object()})


def test_goal_env_forwards_scoring_only():
    env = GoalEnv(SpyEnv(32), colour_bin=0, camera="external")
    for name in ("world", "tracker", "resets", "xy"):
        assert not hasattr(env, name), f"GoalEnv forwards {name!r}"
    env.reset("right", 3)
    assert isinstance(env.success(), bool) and 0 <= env.progress() <= 1 and env.diagnostics() == {}


@pytest.mark.parametrize("policy", ["adapter", "base", "onnx"])
def test_evaluation_never_reads_sim_state_while_the_policy_acts(goal_policy, policy):
    if policy == "onnx":
        pytest.importorskip("onnxruntime")
        pytest.importorskip("onnx")
    base, ad, goal = goal_policy
    demo = synth.episode(9, kind="hand", task="right")
    ev = evaluate.run(_params(policy=policy), {"base": base, "adapter": ad, "demo": demo, "goal": goal})
    assert ev.meta["trials"] == 3 and len(ev.arrays["success"]) == 3  # it ran to the end: no SimStateRead


def test_a_policy_that_reads_sim_state_is_caught():
    """The control: the spy does catch a policy that holds the env and reads its world mid-episode, and a
    policy that looks for the world in its observation finds nothing."""
    env = SpyEnv(32)

    def cheat(obs):
        assert "world" not in obs and "tracker_state" not in obs  # dropped by observation()
        env.world
        return np.zeros(4, np.float32)

    with pytest.raises(SimStateRead, match="world was read while the policy acted"):
        rollout(env, cheat, "right", 0, horizon=3)
    honest = rollout(SpyEnv(32), lambda obs: np.array([1, 0, 0, 0], np.float32), "right", 0, horizon=3)
    assert honest.steps >= 1


@pytest.mark.parametrize("kind", ["pause", "moved"])
@pytest.mark.parametrize("policy", ["adapter", "base", "onnx"])
def test_a_sequenced_cue_moves_on_from_observations_only(goal_policy, policy, kind):
    """Issue 27: with one cue per sub-trajectory, the sequencer runs while the policy acts (the spy's
    world and tracker raise then) and moves on at the same steps in evaluation and in the runtime.
    "moved" also reads the goal camera's frames each step: the toy's goal object never moves 90% of
    the image, so no path moves on (and one that handed it no frames would raise)."""
    if policy == "onnx":
        pytest.importorskip("onnxruntime")
        pytest.importorskip("onnx")
    from pipeline.policy.sequencer import PauseRule, sequencer_spec
    from schemas.artefact import Artefact

    base, ad, goal = goal_policy
    every_step_still = PauseRule(still_speed_rad_s=10.0, still_steps=1, min_steps=3)  # a switch at step 3, then 6
    seq_goal = Artefact("goal", 1, {}, {**goal.meta, "subgoals": [{"colour_bin": goal.meta["colour_bin"],
                                                                   "anchor": goal.meta["anchor"]}] * 3,
                                        "sequencer": sequencer_spec(kind, every_step_still, 0.9)})
    demo = synth.episode(9, kind="hand", task="right")
    ev = evaluate.run(_params(policy=policy), {"base": base, "adapter": ad, "demo": demo, "goal": seq_goal})
    steps = ev.arrays["steps"]
    want = [[t for t in (3, 6) if t < n and kind == "pause"] for n in steps]  # on steps the episode reached
    rows = ev.arrays.get("switch_step", np.full((len(steps), 0), -1))  # absent where nothing moved on
    got = [[int(t) for t in row if t >= 0] for row in rows]
    assert got == want
