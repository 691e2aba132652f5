"""Simulated logs read back through the ingest/groundtruth stages and an independent reader."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.logs.write import write_mcap
from pipeline.stage import RawLog
from sim.handdemo import hand_demo
from sim.play import play_episode


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    d = tmp_path_factory.mktemp("simlogs")
    play = play_episode(5, 25, image_size=32)
    hand = hand_demo("cook", seed=3, n_subtasks=2, camera_shift_deg=20, axis="pitch", image_size=32)
    return play, write_mcap(d / "play.mcap", play), hand, write_mcap(d / "hand.mcap", hand)


def test_ingest_reads_play_and_hand_logs(logs):
    from pipeline.stages import ingest

    play, pp, hand, hp = logs
    ep = ingest.run(ingest.IngestParams(width=32, height=32), {"raw": RawLog(pp, "p", "play")})
    assert np.array_equal(ep.arrays["t_ns"], play.t_ns)
    assert ep.arrays["frames/external"].shape == (25, 32, 32, 3)
    assert np.abs(ep.arrays["frames/over_shoulder"].astype(int) - play.frames["over_shoulder"]).mean() < 8  # JPEG
    np.testing.assert_allclose(ep.arrays["joint_pos_rad"], play.joint_pos_rad, atol=1e-6)
    np.testing.assert_allclose(ep.arrays["joint_vel_rad_s"], play.joint_vel_rad_s, atol=1e-5)
    np.testing.assert_allclose(ep.arrays["action"], play.action, atol=1e-6)
    assert ep.meta["joint_names"] == play.joint_names and ep.meta["fps"] == 5.0
    hd = ingest.run(ingest.IngestParams(width=32, height=32), {"raw": RawLog(hp, "h", "hand")})
    assert hd.meta["task"] == "cook" and hd.meta["n_subtasks"] == 2
    assert "joint_pos_rad" not in hd.arrays and hd.arrays["frames/external"].shape[0] == len(hand.t_ns)


def test_groundtruth_stage_reads_sim_topics(logs):
    from pipeline.stages import groundtruth

    play, pp, hand, hp = logs
    gt = groundtruth.run(groundtruth.GroundtruthParams(), {"raw": RawLog(pp, "p", "play")})
    np.testing.assert_allclose(gt.arrays["px/external"], play.sim["px/external"], atol=1e-4)
    assert np.array_equal(gt.arrays["task_id"], play.sim["task_id"])
    assert gt.meta["labels"] == play.sim_labels
    hg = groundtruth.run(groundtruth.GroundtruthParams(), {"raw": RawLog(hp, "h", "hand")})
    assert hg.meta["scene"] == {"camera_shift_deg": 20.0, "axis": "pitch", "ood": False, "ood_variant": 0}
    assert hg.arrays["visible/external"].shape == (len(hand.t_ns), 1)


def test_rosbags_anyreader_reads_the_log(logs):
    from rosbags.highlevel import AnyReader

    play, pp, _, _ = logs
    with AnyReader([pp]) as r:
        topics = {c.topic: c.msgtype for c in r.connections}
        assert topics["/camera/external/image/compressed"] == "sensor_msgs/msg/CompressedImage"
        assert topics["/joint_states"] == "sensor_msgs/msg/JointState"
        assert "/sim/px/external" in topics and "/action" in topics
        conns = [c for c in r.connections if c.topic == "/joint_states"]
        msgs = [r.deserialize(raw, c.msgtype) for c, _, raw in r.messages(connections=conns)]
    assert len(msgs) == 25 and list(msgs[3].name) == play.joint_names
    np.testing.assert_allclose(msgs[3].position, play.joint_pos_rad[3])


def test_scene_metadata_is_json(logs):
    from mcap.reader import make_reader

    _, _, hand, hp = logs
    with open(hp, "rb") as f:
        meta = {m.name: m.metadata for m in make_reader(f).iter_metadata()}
    assert meta["hand_demo"] == {"task": "cook", "n_subtasks": "2"}
    assert json.loads(meta["sim"]["scene"])["axis"] == "pitch"


def test_the_hand_pauses_between_subtasks():
    from sim.handdemo import IDLE_STEPS, PAUSE_STEPS

    def idle_inside(b):
        prim = b.sim["primitive_index"].reshape(-1)
        return int((prim[IDLE_STEPS:-IDLE_STEPS] < 0).sum())  # idle frames between the first and last subtask

    assert idle_inside(hand_demo("cook", seed=4, n_subtasks=2, image_size=16)) == PAUSE_STEPS >= 1
    assert idle_inside(hand_demo("cook", seed=4, n_subtasks=2, image_size=16, pause_steps=0)) == 0
