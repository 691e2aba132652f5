"""`hand adapt` and `hand export lerobot|onnx` on a video hand demo, through the real stages at toy sizes."""
from __future__ import annotations

import json

import numpy as np
import pytest

pytest.importorskip("av")
pytest.importorskip("pyarrow")
ort = pytest.importorskip("onnxruntime")
onnx = pytest.importorskip("onnx")

from pipeline.cli.main import main  # noqa: E402
from pipeline.export.video import write_video  # noqa: E402
from pipeline.logs.synthetic import synthetic_hand  # noqa: E402
from tests.conftest import write_play  # noqa: E402

CAMS = ("external", "over_shoulder")
TOY = ["--set", "stages.pretrain.steps=3", "--set", "stages.pretrain.batch=8", "--set", "stages.pretrain.d_model=32",
       "--set", "stages.pretrain.ff_dim=64", "--set", "stages.pretrain.n_heads=2", "--set", "stages.pretrain.keypoints=4",
       "--set", "stages.pretrain.image_size=16", "--set", "stages.pretrain.conv_channels=[8,16]",
       "--set", "stages.finetune.steps=3", "--set", "stages.finetune.batch=8", "--set", "stages.retrieve.k=3",
       "--set", "stages.ingest.width=32", "--set", "stages.ingest.height=32"]


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("export")
    write_play(tmp / "play", 3, n_frames=30, width=48, height=48, cameras=CAMS)
    hb = synthetic_hand(seed=4, n_frames=30, width=48, height=48, task="press_button", n_subtasks=1)
    t_ns = hb.t_ns + np.arange(len(hb.t_ns)) ** 2 * 200_000  # a variable frame rate
    demo = write_video(tmp / "demo.mp4", hb.frames["external"], t_ns)
    base = ["--store", str(tmp / "store"), *TOY]
    return tmp, demo, base, ["--play", str(tmp / "play"), "--no-viz", "-j", "1"]


def test_adapt_then_export_a_video_demo(world, capsys):
    tmp, demo, base, flags = world
    assert main([*base, "adapt", str(demo), "--task", "press_button", "--subtasks", "1", *flags]) == 0
    assert "adapter: " in capsys.readouterr().out

    out = tmp / "ds"
    assert main([*base, "export", "lerobot", str(demo), "--task", "press_button", "--subtasks", "1",
                 "--out", str(out), *flags]) == 0
    info = json.loads((out / "meta/info.json").read_text())
    assert info["codebase_version"] == "v3.0" and info["total_episodes"] >= 1
    assert "retrieval.weight" in info["features"]
    assert all((out / f"videos/observation.images.{c}/chunk-000/file-000.mp4").is_file() for c in CAMS)

    onnx_path = tmp / "policy.onnx"
    assert main([*base, "export", "onnx", str(demo), "--task", "press_button", "--subtasks", "1",
                 "--out", str(onnx_path), *flags]) == 0
    text = capsys.readouterr().out
    diff = float(text.split("max |diff| = ")[1].split()[0])
    assert diff < 1e-4, text
    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    fr = np.zeros((4, 2, 16, 16, 3), np.uint8)
    # 6 joint angles, 6 joint velocities, and the goal cue's (x, y): the demo's colour bin is in the metadata
    (act,) = sess.run(["action"], {"frames": fr, "proprio": np.zeros((4, 14), np.float32)})
    assert act.shape == (4, 5, 7) and np.all(np.isfinite(act))  # a batch of 4, chunk 5, 6 joints + gripper
    props = {p.key: p.value for p in onnx.load(str(onnx_path)).metadata_props}
    goal = json.loads(props["hand.goal"])
    assert goal["camera"] == "external" and isinstance(goal["colour_bin"], int)
    # what the runtime needs: how evaluation blended chunks and the size it rendered at (format 2)
    assert json.loads(props["hand.format"]) == 2 and json.loads(props["hand.camera_px"]) == 128
    assert json.loads(props["hand.execution"])["execution"] == "ensemble"
    from pipeline.deploy import Policy

    policy = Policy.load(onnx_path)
    assert policy.meta.proprio_dims == (6, 6, 2) and policy.meta.goal["colour_bin"] == goal["colour_bin"]


def test_export_without_a_task_says_how_to_fix(world, capsys):
    tmp, demo, base, flags = world
    rc = main([*base, "export", "lerobot", str(demo), "--subtasks", "1", "--out", str(tmp / "ds2"), *flags])
    assert rc == 2 and "--task" in capsys.readouterr().err
