"""`hand deploy replay`: a small MCAP written by the public writer, through the runtime, to /policy/action."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.cli.main import main
from pipeline.logs.write import write_mcap
from schemas.contract import LogBundle
from pipeline.policy import synthetic as synth

pytest.importorskip("onnxruntime")


def _log(path, t: int = 12):
    ep = synth.episode(5, t=t, size=32)  # a green square moving; 4 joints, 3-wide actions
    a = ep.arrays
    bundle = LogBundle(t_ns=a["t_ns"] + 10**9, frames={c: a[f"frames/{c}"] for c in synth.CAMS},
                       joint_names=[f"j{i}" for i in range(4)], joint_pos_rad=a["joint_pos_rad"].astype(np.float64),
                       joint_vel_rad_s=a["joint_vel_rad_s"].astype(np.float64), action=a["action"].astype(np.float64))
    return write_mcap(path, bundle, image_format="png"), ep  # png: lossless, so the frames read back exactly


def _topic(path, topic):
    from pipeline.logs.readers import open_log

    with open_log(path) as src:
        rows = [(t, m.data) for _, _, t, m in src.read([topic])]
        return np.array([r[0] for r in rows]), np.stack([r[1] for r in rows]), src.metadata()


def test_replay_writes_the_policy_actions_beside_the_recorded_ones(tmp_path, onnx_file, capsys):
    from pipeline.deploy import Policy

    log, ep = _log(tmp_path / "run.mcap")
    out = tmp_path / "actions.mcap"
    assert main(["deploy", "replay", str(log), "--policy", str(onnx_file), "--out", str(out)]) == 0
    assert "/policy/action (12 actions of 3) beside /action" in capsys.readouterr().out
    t_pol, pol, meta = _topic(out, "/policy/action")
    t_rec, rec, _ = _topic(out, "/action")
    assert np.array_equal(t_pol, ep.arrays["t_ns"] + 10**9) and np.array_equal(t_pol, t_rec)
    assert np.allclose(rec, ep.arrays["action"], atol=1e-6)  # the recorded action in force at each frame
    assert meta["hand_deploy"]["topic"] == "/policy/action"
    # the same actions as the runtime driven by hand on the log's frames and joints
    p = Policy.load(onnx_file)
    a = ep.arrays
    fr = lambda i: {c: a[f"frames/{c}"][i] for c in synth.CAMS}  # noqa: E731
    p.reset(fr(0))
    want = np.stack([p.act(fr(i), a["joint_pos_rad"][i], a["joint_vel_rad_s"][i]) for i in range(12)])
    assert np.abs(pol - want).max() < 1e-6


def test_replay_errors_say_what_to_fix(tmp_path, onnx_file, capsys):
    log, _ = _log(tmp_path / "run.mcap", t=4)
    assert main(["deploy", "replay", str(tmp_path / "nope.mcap"), "--policy", str(onnx_file),
                 "--out", str(tmp_path / "a.mcap")]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["deploy", "replay", str(log), "--policy", str(tmp_path / "x.onnx"), "--out", str(tmp_path / "a.mcap")]) == 2
    assert "x.onnx: the policy file: expected an .onnx file" in capsys.readouterr().err
    one_cam = write_mcap(tmp_path / "one.mcap", LogBundle(
        t_ns=np.arange(4) * 10**8 + 1, frames={"external": np.zeros((4, 32, 32, 3), np.uint8)},
        joint_pos_rad=np.zeros((4, 4)), joint_vel_rad_s=np.zeros((4, 4)), action=np.zeros((4, 3))))
    assert main(["deploy", "replay", str(one_cam), "--policy", str(onnx_file), "--out", str(tmp_path / "a.mcap")]) == 1
    assert "no images for the policy's camera(s) ['over_shoulder']" in capsys.readouterr().err
    six = write_mcap(tmp_path / "six.mcap", LogBundle(
        t_ns=np.arange(4) * 10**8 + 1, frames={c: np.zeros((4, 32, 32, 3), np.uint8) for c in synth.CAMS},
        joint_pos_rad=np.zeros((4, 6)), joint_vel_rad_s=np.zeros((4, 6)), action=np.zeros((4, 7))))
    assert main(["deploy", "replay", str(six), "--policy", str(onnx_file), "--out", str(tmp_path / "a.mcap")]) == 2
    assert "joint_pos: expected 4 values" in capsys.readouterr().err
