"""The torch-free runtime: metadata, the goal cue as evaluation locates it, checked inputs, no torch."""
from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest

from pipeline.errors import DeployError, HandError
from pipeline.policy.goal import GOAL_KEY, GoalEnv
from pipeline.policy.toyenv import ToyEnv

ort = pytest.importorskip("onnxruntime")


def test_load_reads_what_the_file_needs(onnx_file):
    from pipeline.deploy import FORMAT_VERSION, Policy

    p = Policy.load(onnx_file)
    m = p.meta
    assert m.format == FORMAT_VERSION and m.cameras == ("external", "over_shoulder") and m.image_size == 16
    assert m.proprio_keys == ("joint_pos_rad", "joint_vel_rad_s", GOAL_KEY) and m.proprio_dims == (4, 4, 2)
    assert m.execution == {"execution": "ensemble", "m": 0.1, "newest_first": False, "average_gripper": True,
                           "gripper_dim": -1}
    assert m.camera_px == 32 and m.goal["camera"] == "external" and m.goal["anchor"] == [0.3, 0.6]
    assert p.n_joints == 4 and m.task == "right" and "right" in repr(p)


def test_reset_locates_the_cue_as_the_evaluation_env_does(onnx_file, goal_policy):
    from pipeline.deploy import Policy

    _, _, goal = goal_policy
    p = Policy.load(onnx_file)
    for seed in range(5):
        want = GoalEnv(ToyEnv(32), goal.meta["colour_bin"], "external", goal.meta["anchor"]).reset("right", seed)
        obs = ToyEnv(32).reset("right", seed)
        p.reset(obs["frames"])
        assert np.array_equal(p.target, want[GOAL_KEY]) and p.target.dtype == np.float32
    p.reset({"external": np.zeros((32, 32, 3), np.uint8), "over_shoulder": np.zeros((32, 32, 3), np.uint8)})
    assert p.target.tolist() == [0.5, 0.5]  # the colour nowhere in view: the centre, as in evaluation


def test_a_goal_vote_with_missing_anchor_travels_to_the_runtime(onnx_file, goal_policy):
    from pipeline.deploy import Policy
    from pipeline.export.onnx import runtime_meta
    from pipeline.stages.evaluate import EvaluateParams

    base, _, goal = goal_policy
    ev = EvaluateParams(env="toy", image_size=32)
    assert "missing" not in runtime_meta(base.meta, goal.meta, ev)["goal"]  # the default: the centre
    assert runtime_meta(base.meta, {**goal.meta, "missing": "anchor"}, ev)["goal"]["missing"] == "anchor"
    p = Policy.load(onnx_file)
    p.meta.goal["missing"] = "anchor"  # as a file exported from such a vote reads
    blank = {"external": np.zeros((32, 32, 3), np.uint8), "over_shoulder": np.zeros((32, 32, 3), np.uint8)}
    p.reset(blank)
    np.testing.assert_allclose(p.target, goal.meta["anchor"])  # not in view: the anchor, as GoalEnv does


def test_cue_jpeg_travels_to_the_runtime(onnx_file, goal_policy):
    """``[stages.goal_vote] cue_jpeg``: the runtime passes the first frame through JPEG before it locates
    the colour, as evaluation's GoalEnv does."""
    from pipeline.deploy import Policy
    from pipeline.export.onnx import runtime_meta
    from pipeline.policy.goal import locate_goal
    from pipeline.stages.evaluate import EvaluateParams

    base, _, goal = goal_policy
    ev = EvaluateParams(env="toy", image_size=32)
    assert "cue_jpeg" not in runtime_meta(base.meta, goal.meta, ev)["goal"]
    assert runtime_meta(base.meta, {**goal.meta, "cue_jpeg": 30}, ev)["goal"]["cue_jpeg"] == 30
    p = Policy.load(onnx_file)
    frames = ToyEnv(32).reset("right", 0)["frames"]
    g = p.meta.goal
    plain = locate_goal(frames[g["camera"]], int(g["colour_bin"]), g.get("anchor"), str(g.get("missing", "centre")))
    coded = locate_goal(frames[g["camera"]], int(g["colour_bin"]), g.get("anchor"), str(g.get("missing", "centre")),
                        jpeg_quality=30)
    assert not np.allclose(plain, coded), "JPEG at quality 30 should move this frame's cue"
    p.meta.goal["cue_jpeg"] = 30  # as a file exported from such a vote reads
    p.reset(frames)
    np.testing.assert_allclose(p.target, coded)


def test_a_sequenced_cue_travels_to_the_runtime_and_needs_joint_velocities(onnx_file, goal_policy):
    """Issue 27: a long-horizon demo's subgoals and sequencer are in hand.goal; the runtime moves the cue
    on the step the arm pauses, and without joint_vel it says what it needs."""
    from pipeline.deploy import Policy
    from pipeline.export.onnx import runtime_meta
    from pipeline.policy.sequencer import PauseRule, sequencer_spec
    from pipeline.stages.evaluate import EvaluateParams

    base, _, goal = goal_policy
    spec = sequencer_spec("pause", PauseRule(min_steps=2))
    subgoals = [{"colour_bin": goal.meta["colour_bin"], "anchor": goal.meta["anchor"]}, {"colour_bin": 0}]
    meta = runtime_meta(base.meta, {**goal.meta, "subgoals": subgoals, "sequencer": spec}, EvaluateParams(env="toy", image_size=32))
    assert meta["goal"]["subgoals"] == subgoals and meta["goal"]["sequencer"] == spec
    assert "subgoals" not in runtime_meta(base.meta, goal.meta, EvaluateParams(env="toy", image_size=32))["goal"]
    p = Policy.load(onnx_file)
    p.meta.goal.update(subgoals=subgoals, sequencer=spec)  # as a file exported from such a vote reads
    obs = ToyEnv(32).reset("right", 0)
    p.reset(obs["frames"])
    first = p.target.copy()
    still = np.zeros(4, np.float32)
    for _ in range(3):  # the reset's step, then two still steps past min_steps: the cue moves to bin 0
        p.act(obs["frames"], obs["joint_pos_rad"], still)
    assert p.sequencer.switched_at == [2] and not np.array_equal(p.target, first)
    p.reset(obs["frames"])
    p.act(obs["frames"], obs["joint_pos_rad"], still)
    with pytest.raises(DeployError, match="joint_vel"):
        p.act(obs["frames"], obs["joint_pos_rad"], None)


def test_act_is_the_torch_control_step(onnx_file, goal_policy):
    """Step for step, the runtime's actions are ChunkRunner's on the same observations (ensembled)."""
    from pipeline.deploy import Policy
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner

    base, ad, goal = goal_policy
    runner = ChunkRunner(*load_policy(base, ad))
    genv = GoalEnv(ToyEnv(32), goal.meta["colour_bin"], "external", goal.meta["anchor"])
    p = Policy.load(onnx_file)
    obs = genv.reset("right", 3)
    p.reset(obs["frames"])
    for _ in range(8):
        a = p.act(obs["frames"], obs["joint_pos_rad"], obs["joint_vel_rad_s"])
        want = runner(obs)
        assert a.shape == want.shape == (3,) and a.dtype == np.float64
        assert np.abs(a - want).max() < 1e-4
        obs = genv.step(want)
    assert len(p.ens.preds) == p.meta.chunk  # a full window of overlapping chunks was blended


def test_wrong_inputs_name_what_the_file_expects(onnx_file):
    from pipeline.deploy import Policy

    p = Policy.load(onnx_file)
    fr = {"external": np.zeros((32, 32, 3), np.uint8), "over_shoulder": np.zeros((32, 32, 3), np.uint8)}
    with pytest.raises(DeployError, match="reset"):
        p.act(fr, np.zeros(4), np.zeros(4))
    with pytest.raises(DeployError, match=r"cameras \['external'\].*missing \['external'\]"):
        p.reset({"over_shoulder": fr["over_shoulder"]})  # the cue is located in the goal camera
    p.reset(fr)
    with pytest.raises(DeployError, match=r"cameras \['external', 'over_shoulder'\].*missing \['over_shoulder'\]"):
        p.act({"external": fr["external"]}, np.zeros(4), np.zeros(4))
    with pytest.raises(DeployError, match=r"joint_pos: expected 4 values.*got 6 values"):
        p.act(fr, np.zeros(6), np.zeros(4))
    with pytest.raises(DeployError, match=r"joint_vel: expected 4 values \(joint_vel_rad_s\).*None"):
        p.act(fr, np.zeros(4))
    with pytest.raises(DeployError, match=r"frames\['external'\]: expected an \(H, W, 3\) uint8"):
        p.act({**fr, "external": np.zeros((32, 32), np.uint8)}, np.zeros(4), np.zeros(4))
    with pytest.raises(DeployError, match=r"\(2, H, W, 3\) array"):
        p.act(np.zeros((3, 32, 32, 3), np.uint8), np.zeros(4), np.zeros(4))
    assert p.act(np.stack([fr["external"], fr["over_shoulder"]]), np.zeros(4), np.zeros(4)).shape == (3,)
    assert issubclass(DeployError, HandError)


def test_a_file_that_is_not_a_hand_policy_says_how_to_fix(tmp_path, onnx_file):
    import onnx

    from pipeline.deploy import Policy

    with pytest.raises(DeployError, match="no such file"):
        Policy.load(tmp_path / "nope.onnx")
    m = onnx.load(str(onnx_file))
    del m.metadata_props[:]
    onnx.save(m, str(tmp_path / "bare.onnx"))
    with pytest.raises(DeployError, match="metadata 'hand.io'.*Fix: re-export"):
        Policy.load(tmp_path / "bare.onnx")
    m = onnx.load(str(onnx_file))
    for e in m.metadata_props:
        if e.key == "hand.format":
            e.value = json.dumps(99)
    onnx.save(m, str(tmp_path / "future.onnx"))
    with pytest.raises(DeployError, match="format <= 2"):
        Policy.load(tmp_path / "future.onnx")


def test_importing_and_running_the_runtime_imports_no_torch(onnx_file):
    code = f"""
import sys
import numpy as np
from pipeline.deploy import Policy
import pipeline.deploy.replay, pipeline.cli.deploy  # `hand deploy replay` needs no torch either
p = Policy.load({str(onnx_file)!r})
fr = {{c: np.zeros((32, 32, 3), np.uint8) for c in p.cameras}}
p.reset(fr)
a = p.act(fr, np.zeros(4), np.zeros(4))
assert a.shape == (3,), a.shape
bad = sorted(m for m in sys.modules if m.split('.')[0] in ('torch', 'torchvision', 'rerun'))
print('LOADED', bad)
"""
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "LOADED []" in out.stdout, out.stdout
