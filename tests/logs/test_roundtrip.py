"""Every accepted encoding, written by the public writers, reads back to the same episode."""
from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from pipeline.logs.readers import LOG_READERS, open_log
from pipeline.logs.synthetic import synthetic_hand, synthetic_play
from pipeline.logs.write import write_mcap
from pipeline.logs.encodings import write_foxglove_mcap, write_rosbag1, write_rosbag2
from pipeline.stage import RawLog
from pipeline.stages import ingest

W = H = 32


def _ingest(path: Path, kind: str = "play", **params):
    p = ingest.IngestParams(width=W, height=H, **params)
    return ingest.run(p, {"raw": RawLog(path, "0" * 64, kind)})


def _psnr(a: np.ndarray, b: np.ndarray) -> float:
    mse = np.mean((a.astype(np.float64) - b.astype(np.float64)) ** 2)
    return float("inf") if mse == 0 else 10 * np.log10(255.0**2 / mse)


WRITERS = {
    "ros2-mcap-jpeg": (lambda p, b: write_mcap(p / "x.mcap", b), "mcap/cdr", 25.0),
    "ros2-mcap-png": (lambda p, b: write_mcap(p / "x.mcap", b, image_format="png"), "mcap/cdr", None),
    "ros2-mcap-raw": (lambda p, b: write_mcap(p / "x.mcap", b, image_format="raw"), "mcap/cdr", None),
    "rosbag1": (lambda p, b: write_rosbag1(p / "x.bag", b, image_format="png"), "rosbag1", None),
    "rosbag2-db3": (lambda p, b: write_rosbag2(p / "x", b, image_format="raw"), "rosbag2/sqlite3", None),
    "rosbag2-mcap": (lambda p, b: write_rosbag2(p / "x", b, storage="mcap"), "rosbag2/mcap", 25.0),
}


@pytest.mark.parametrize("name", sorted(WRITERS))
def test_play_roundtrip(tmp_path, name):
    write, fmt, min_psnr = WRITERS[name]
    b = synthetic_play(seed=3, n_frames=12, width=W, height=H, cameras=("external", "over_shoulder"))
    path = write(tmp_path, b)
    ep = _ingest(path)
    assert ep.meta["source_format"] == fmt
    assert ep.meta["cameras"] == ["external", "over_shoulder"] and ep.meta["kind"] == "play"
    np.testing.assert_array_equal(ep.arrays["t_ns"], b.t_ns)
    for cam in b.frames:
        got, want = ep.arrays[f"frames/{cam}"], b.frames[cam]
        assert got.shape == want.shape and got.dtype == np.uint8
        if min_psnr is None:
            np.testing.assert_array_equal(got, want)  # lossless encodings are exact
        else:
            assert _psnr(got, want) > min_psnr
    np.testing.assert_allclose(ep.arrays["joint_pos_rad"], b.joint_pos_rad, rtol=1e-6, atol=1e-6)
    np.testing.assert_allclose(ep.arrays["joint_vel_rad_s"], b.joint_vel_rad_s, rtol=1e-6, atol=1e-5)
    np.testing.assert_allclose(ep.arrays["action"], b.action, rtol=1e-6, atol=1e-6)
    assert ep.meta["joint_names"] == b.joint_names
    assert not any(k.startswith("sim") or "task_id" in k for k in ep.arrays)  # /sim/ never read


@pytest.mark.parametrize("fmt", ["jpeg", "raw"])
def test_foxglove_hand_roundtrip(tmp_path, fmt):
    b = synthetic_hand(seed=1, n_frames=8, width=W, height=H, task="press_button", n_subtasks=2)
    ep = _ingest(write_foxglove_mcap(tmp_path / "h.mcap", b, image_format=fmt), kind="hand")
    assert ep.meta["source_format"] == "mcap/protobuf"
    assert (ep.meta["task"], ep.meta["n_subtasks"]) == ("press_button", 2)
    assert set(ep.arrays) == {"frames/external", "t_ns"}
    if fmt == "raw":
        np.testing.assert_array_equal(ep.arrays["frames/external"], b.frames["external"])
    else:
        assert _psnr(ep.arrays["frames/external"], b.frames["external"]) > 25


def test_hand_metadata_in_ros2_bag(tmp_path):
    b = synthetic_hand(seed=2, n_frames=6, width=W, height=H, task="open_microwave", n_subtasks=3)
    ep = _ingest(write_rosbag2(tmp_path / "bag", b), kind="hand")
    assert (ep.meta["task"], ep.meta["n_subtasks"]) == ("open_microwave", 3)


def test_resize_and_remap(tmp_path):
    b = synthetic_play(seed=0, n_frames=5, width=64, height=48)
    topics = {"camera.external": "/cam0/jpeg", "joint_states": "/arm/joints", "action": "/arm/cmd"}
    path = write_mcap(tmp_path / "lab.mcap", b, topics=topics)
    with open_log(path) as src:
        assert {"/cam0/jpeg", "/arm/joints", "/arm/cmd"} <= set(src.topics())
    ep = _ingest(path, topics=topics)
    assert ep.arrays["frames/external"].shape == (5, H, W, 3)
    assert ep.meta["source_px"] == {"external": [64, 48]} and ep.meta["topics"]["joint_states"] == "/arm/joints"


def test_synthetic_is_deterministic_and_pauses():
    a, b = synthetic_play(seed=5), synthetic_play(seed=5)
    for cam in a.frames:
        np.testing.assert_array_equal(a.frames[cam], b.frames[cam])
    np.testing.assert_array_equal(a.joint_pos_rad, b.joint_pos_rad)
    assert not np.array_equal(a.frames["external"], synthetic_play(seed=6).frames["external"])
    pause = a.sim["primitive_index"] < 0
    speed = np.abs(a.joint_vel_rad_s).max(1)
    assert pause.sum() > 5 and np.median(speed[pause]) < 1e-6 < np.median(speed[~pause])
    px = a.sim["px/external"]  # the disc is drawn where ground truth says
    i = 7
    x, y = np.rint(px[i]).astype(int)
    assert tuple(a.frames["external"][i, y, x]) == (255, 115, 0)  # the gripper marker's orange
    assert synthetic_hand(task="t", n_subtasks=4).metadata == {"task": "t", "n_subtasks": "4"}


def test_write_is_atomic(tmp_path, monkeypatch):
    """A writer that fails half-way leaves neither the log nor its temp folder behind."""
    import pipeline.logs.write as w

    b = synthetic_play(seed=0, n_frames=6, width=W, height=H)
    calls = []
    real = w.encode_image

    def flaky(*a, **k):
        calls.append(1)
        if len(calls) == 3:
            raise OSError("disk full")
        return real(*a, **k)

    monkeypatch.setattr(w, "encode_image", flaky)
    with pytest.raises(OSError, match="disk full"):
        w.write_mcap(tmp_path / "bad.mcap", b)
    assert len(calls) == 3 and list(tmp_path.iterdir()) == []
    monkeypatch.setattr(w, "encode_image", real)
    w.write_mcap(tmp_path / "good.mcap", b)
    assert [p.name for p in tmp_path.iterdir()] == ["good.mcap"]


def test_readers_decline_foreign_input(tmp_path):
    """Each factory returns None for input that is not its own; open_log names the readers."""
    from pipeline.errors import LogError

    junk = tmp_path / "notes.txt"
    junk.write_text("hello")
    mcap = write_mcap(tmp_path / "x.mcap", synthetic_hand(n_frames=2, width=W, height=H))
    open_log(mcap).close()
    assert LOG_READERS.get("rosbags")(mcap) is None
    assert LOG_READERS.get("mcap")(junk) is None and LOG_READERS.get("rosbags")(junk) is None
    assert LOG_READERS.get("mcap")(tmp_path) is None
    with pytest.raises(LogError, match=r"notes.txt: no reader accepts this file.*Fix: convert"):
        open_log(junk)


def test_a_new_format_is_one_factory(tmp_path, monkeypatch):
    """Registering one factory is all a new log format needs."""
    from pipeline.logs.messages import Image
    from pipeline.logs.readers.base import LogSource

    class CsvSource(LogSource):  # toy format: one raw grey 4x4 image per line
        format = "csv"

        def __init__(self, path):
            self.path = path

        def topics(self):
            return {"/camera/external/image_raw": "sensor_msgs/msg/Image"}

        def metadata(self):
            return {"hand_demo": {"task": "wave"}}

        def read(self, topics):
            for i, line in enumerate(self.path.read_text().split()):
                img = Image(False, "mono8", bytes([int(line)] * 16), 4, 4)  # 4x4 grey
                yield "/camera/external/image_raw", i, (i + 1) * 10**8, img

    p = tmp_path / "demo.csv"
    p.write_text("10\n20\n30\n")
    monkeypatch.setitem(LOG_READERS._items, "csv", lambda path: CsvSource(path) if path.suffix == ".csv" else None)
    ep = ingest.run(ingest.IngestParams(width=8, height=8), {"raw": RawLog(p, "0" * 64, "hand")})
    assert ep.meta["source_format"] == "csv" and ep.meta["task"] == "wave"
    np.testing.assert_array_equal(ep.arrays["frames/external"][:, 0, 0], [[10] * 3, [20] * 3, [30] * 3])
