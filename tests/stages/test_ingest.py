"""ingest: alignment of joints and actions to camera frames, params, hand metadata, /sim/ never read."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, LogError
from pipeline.logs.msgdefs import MSGDEFS, header
from pipeline.logs.synthetic import synthetic_hand
from pipeline.logs.write import encode_image, multiarray, write_mcap
from pipeline.stage import RawLog
from pipeline.stages import ingest
from schemas.layouts import EPISODE

T0 = 1_000_000_000_000


def _multirate_log(path, with_velocity=True, delay_ns=0):
    """Camera at 10 Hz from t=0.05 s, joints at 50 Hz (pos = 2 t rad), actions at 4 Hz (value = index)."""
    from mcap_ros2.writer import Writer

    img = encode_image(np.full((16, 24, 3), 128, np.uint8), "png")
    msgs = []  # (t_ns, topic, type, message)
    for i in range(10):
        t = T0 + 50_000_000 + i * 100_000_000
        msgs.append((t, "/camera/external/image/compressed", "sensor_msgs/msg/CompressedImage",
                     {"header": header(t), "format": "png", "data": img}))
    for i in range(60):
        t = T0 + i * 20_000_000
        s = (t - T0) / 1e9
        msgs.append((t, "/joint_states", "sensor_msgs/msg/JointState",
                     {"header": header(t), "name": ["a", "b"], "position": [2 * s, -s],
                      "velocity": [2.0, -1.0] if with_velocity else [], "effort": []}))
    for i in range(5):
        t = T0 + i * 250_000_000
        msgs.append((t, "/action", "std_msgs/msg/Float64MultiArray", multiarray(np.array([float(i), 0.5]))))
    with open(path, "wb") as f:
        w = Writer(f)
        sch = {k: w.register_msgdef(k, v) for k, v in MSGDEFS.items()}
        for t, topic, typ, m in sorted(msgs, key=lambda x: x[0]):
            w.write_message(topic, sch[typ], m, log_time=t + delay_ns, publish_time=t + delay_ns)  # received later
        w.finish()
    return path


def test_alignment_to_camera_frames(tmp_path):
    p = _multirate_log(tmp_path / "m.mcap")
    ep = ingest.run(ingest.IngestParams(width=24, height=16), {"raw": RawLog(p, "a" * 64, "play")})
    t = ep.arrays["t_ns"]
    s = (t - T0) / 1e9  # frame times, s
    np.testing.assert_allclose(ep.arrays["joint_pos_rad"][:, 0], 2 * s, atol=1e-6)  # interpolated
    np.testing.assert_allclose(ep.arrays["joint_vel_rad_s"], np.tile([2.0, -1.0], (10, 1)), atol=1e-6)
    # action in force = last one sent at or before the frame: 0.05->0, 0.25->1 (sent exactly then), 0.95->3
    np.testing.assert_array_equal(ep.arrays["action"][:, 0], np.floor(s / 0.25 + 1e-9))
    assert ep.meta["joint_names"] == ["a", "b"] and ep.meta["fps"] == pytest.approx(10.0)
    for k in ep.arrays:  # the schema names every array and meta key the stage writes
        assert k in EPISODE.arrays or k.startswith("frames/")
    assert set(ep.meta) == set(EPISODE.meta) - {"world"}  # world: only a simulated demo outside the kitchen


def test_velocity_derived_when_missing(tmp_path):
    p = _multirate_log(tmp_path / "m.mcap", with_velocity=False)
    ep = ingest.run(ingest.IngestParams(width=24, height=16), {"raw": RawLog(p, "a" * 64, "play")})
    np.testing.assert_allclose(ep.arrays["joint_vel_rad_s"][:, 0], 2.0, atol=1e-4)


def test_hand_log_and_sim_topics_ignored(tmp_path):
    b = synthetic_hand(seed=0, n_frames=6, width=32, height=24, task="reach_block", n_subtasks=3)
    p = write_mcap(tmp_path / "h.mcap", b)
    ep = ingest.run(ingest.IngestParams(width=16, height=16), {"raw": RawLog(p, "b" * 64, "hand")})
    assert set(ep.arrays) == {"frames/external", "t_ns"}
    assert ep.arrays["frames/external"].shape == (6, 16, 16, 3)
    assert ep.meta["task"] == "reach_block" and ep.meta["n_subtasks"] == 3 and ep.meta["kind"] == "hand"
    assert all(not t.startswith("/sim/") for t in ep.meta["topics"].values())


def test_bad_subtask_metadata(tmp_path):
    b = synthetic_hand(n_frames=3, width=16, height=16)
    b.metadata["n_subtasks"] = "three"
    p = write_mcap(tmp_path / "h.mcap", b)
    with pytest.raises(LogError, match=r"h.mcap: metadata hand_demo.n_subtasks = 'three'. Expected: a positive"):
        ingest.run(ingest.IngestParams(), {"raw": RawLog(p, "b" * 64, "hand")})


@pytest.mark.parametrize("bad, msg", [
    ({"width": 0}, r"width must be in \[8, 4096\] px, got 0"),
    ({"cameras": []}, r"cameras must be one or more distinct names, got \[\]"),
    ({"topics": {"camera.wrist": "/x"}}, r"topics has unknown role\(s\) \['camera.wrist'\]"),
    ({"topics": {"action": "/sim/action"}}, r"topics \['/sim/action'\] are under /sim/, reserved"),
    ({"time_source": "gps"}, r"time_source must be one of \['log', 'header'\], got 'gps'"),
    ({"colour": True}, r"unknown key\(s\) \['colour'\]"),
])
def test_params_rejected(bad, msg):
    with pytest.raises(ConfigError, match=msg):
        build(ingest.IngestParams, bad, "stages.ingest")


def test_sim_topics_are_never_read(tmp_path, monkeypatch):
    from pipeline.logs.readers.mcap import McapSource
    from pipeline.logs.synthetic import synthetic_play

    asked = []
    real = McapSource.read

    def spy(self, topics):
        asked.extend(topics)
        return real(self, topics)

    monkeypatch.setattr(McapSource, "read", spy)
    p = write_mcap(tmp_path / "p.mcap", synthetic_play(n_frames=4, width=16, height=16))
    ingest.run(ingest.IngestParams(), {"raw": RawLog(p, "a" * 64, "play")})
    assert asked and not [t for t in asked if t.startswith("/sim/")]


def test_header_stamps_as_the_clock(tmp_path):
    p = _multirate_log(tmp_path / "m.mcap", delay_ns=7_000_000)  # every message logged 7 ms after its stamp
    by_log = ingest.run(ingest.IngestParams(width=24, height=16), {"raw": RawLog(p, "a" * 64, "play")})
    by_stamp = ingest.run(ingest.IngestParams(width=24, height=16, time_source="header"),
                          {"raw": RawLog(p, "a" * 64, "play")})
    np.testing.assert_array_equal(by_log.arrays["t_ns"] - by_stamp.arrays["t_ns"], 7_000_000)
    np.testing.assert_allclose(by_stamp.arrays["joint_pos_rad"][:, 0], 2 * (by_stamp.arrays["t_ns"] - T0) / 1e9,
                               atol=1e-6)
