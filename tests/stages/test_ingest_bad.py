"""Bad input: each case gives a LogError naming file, topic, message and fix; the log is
quarantined (status failed, exit code 1), other logs complete, and nothing stored changes."""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

import pipeline.logs.write as w
from pipeline.logs.synthetic import synthetic_play
from tests.conftest import SMALL, snapshot, write_play


def _bundle(**kw):
    return synthetic_play(seed=42, **{**SMALL, **kw})


def _flaky_images(monkeypatch, at: int, replace):
    """Make the writer's image encoder return ``replace(rgb, real_bytes)`` for call number ``at``."""
    real, n = w.encode_image, [0]

    def enc(rgb, fmt, q=90):
        n[0] += 1
        data = real(rgb, fmt, q)
        return replace(rgb, fmt) if n[0] == at else data

    monkeypatch.setattr(w, "encode_image", enc)


def truncated(d: Path, mp):
    p = w.write_mcap(d / "bad.mcap", _bundle())
    data = p.read_bytes()
    p.write_bytes(data[: len(data) * 6 // 10])
    return p


def crc_corrupt(d: Path, mp):
    p = w.write_mcap(d / "bad.mcap", _bundle(), compression="none", chunk_size=4096)
    data = bytearray(p.read_bytes())
    i = data.index(b"\xff\xd8\xff", len(data) // 3)  # inside a JPEG inside a chunk
    data[i + 40] ^= 0xFF
    p.write_bytes(bytes(data))
    return p


def missing_topic(d: Path, mp):
    b = _bundle()
    b.joint_pos_rad = b.joint_vel_rad_s = None
    return w.write_mcap(d / "bad.mcap", b)


def unknown_schema(d: Path, mp):
    b = _bundle()
    b.frames = {}  # the camera topic carries a Float64MultiArray instead of images
    return w.write_mcap(d / "bad.mcap", b, topics={"action": "/camera/external/image/compressed"})


def duplicate_time(d: Path, mp):
    b = _bundle()
    b.t_ns = b.t_ns.copy()
    b.t_ns[5] = b.t_ns[4]
    return w.write_mcap(d / "bad.mcap", b)


def backwards_time(d: Path, mp):
    b = _bundle()
    b.t_ns = b.t_ns.copy()
    b.t_ns[[3, 4]] = b.t_ns[[4, 3]]
    return w.write_mcap(d / "bad.mcap", b)


def empty(d: Path, mp):
    b = _bundle(n_frames=1)
    b.t_ns = b.t_ns[:0]
    b.frames = {"external": b.frames["external"][:0]}
    b.joint_pos_rad = b.joint_vel_rad_s = b.action = None
    b.sim = {}
    return w.write_mcap(d / "bad.mcap", b)


def nan_joints(d: Path, mp):
    b = _bundle()
    b.joint_pos_rad = b.joint_pos_rad.copy()
    b.joint_pos_rad[6, 2] = np.nan
    return w.write_mcap(d / "bad.mcap", b)


def undecodable(d: Path, mp):
    _flaky_images(mp, 4, lambda rgb, fmt: b"\xff\xd8\xff\xe0 this is not a jpeg")
    return w.write_mcap(d / "bad.mcap", _bundle())


def mixed_size(d: Path, mp):
    import cv2

    _flaky_images(mp, 3, lambda rgb, fmt: cv2.imencode(".jpg", cv2.resize(rgb, (16, 16)))[1].tobytes())
    return w.write_mcap(d / "bad.mcap", _bundle())


# case -> regex the error must match (file name is checked separately)
CASES = {
    truncated: r"truncated MCAP: the file \(\d+ bytes\) does not end with the MCAP magic.*Expected: a complete MCAP"
               r".*Fix: the recording was cut short",
    crc_corrupt: r"corrupt chunk .*CRC.*Fix: ",
    missing_topic: r"topic /joint_states: missing topic for role 'joint_states'.*Expected: one of \['/joint_states'\]"
                   r".*Fix: remap it in the config",
    unknown_schema: r"topic /camera/external/image/compressed: unknown schema 'std_msgs/msg/Float64MultiArray' "
                    r"for role 'camera.external'.*Expected: one of \['sensor_msgs/msg/CompressedImage'",
    duplicate_time: r"topic /camera/external/image/compressed, message #5, t=.*: duplicate timestamp.*"
                    r"Expected: strictly increasing.*Fix: re-stamp",
    backwards_time: r"message #4, t=.*: timestamp goes backwards",
    empty: r"empty log: no messages.*Fix: ",
    nan_joints: r"topic /joint_states, message #6, t=.*: non-finite joint state \(NaN or inf\) at index 2",
    undecodable: r"topic /camera/external/image/compressed, message #3, t=.*: undecodable jpeg image.*Fix: ",
    mixed_size: r"message #2, t=.*: image size changed to 16x16.*Expected: every image 32x32",
}


@pytest.mark.parametrize("case", list(CASES), ids=lambda c: c.__name__)
def test_bad_log_is_quarantined(hand, capsys, monkeypatch, case):
    write_play(hand.play, 1)
    assert hand("run", "ingest") == 0
    before = snapshot(hand.store)
    bad = case(hand.play, monkeypatch)
    monkeypatch.undo()
    write_play(hand.play, 1, start=7)  # a good log that lands together with the bad one
    capsys.readouterr()

    assert hand("run", "ingest") == 1
    out = capsys.readouterr()
    msg = [ln for ln in out.out.splitlines() if ln.startswith("FAILED ingest")]
    assert len(msg) == 1 and str(bad) in msg[0], out.out
    assert __import__("re").search(CASES[case], msg[0]), msg[0]
    assert "failed; see `hand status`" in out.err

    after = snapshot(hand.store)
    assert {k: after[k] for k in before} == before  # nothing stored was lost or changed
    assert hand("status", "--json", "ingest") == 0
    st = json.loads(capsys.readouterr().out)["ingest"]
    states = sorted((v["state"], k.split("@")[0]) for k, v in st.items())
    assert states == [("done", "play_000.mcap"), ("done", "play_007.mcap"), ("failed", "bad.mcap")]
    err = next(v["error"] for v in st.values() if v["state"] == "failed")
    assert str(bad) in err and __import__("re").search(CASES[case], err)
