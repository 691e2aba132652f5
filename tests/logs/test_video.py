"""Video hand demos: PyAV-encoded sim frames with a variable frame rate and a rotation flag are
ingested upright with their own times, and track like the same frames in an MCAP."""
from __future__ import annotations

import dataclasses
import json
import os

import numpy as np
import pytest

os.environ.setdefault("MUJOCO_GL", "egl")
pytest.importorskip("av")

from pipeline.errors import LogError  # noqa: E402
from pipeline.export.video import write_video  # noqa: E402
from pipeline.logs.readers import open_log  # noqa: E402
from pipeline.logs.write import write_mcap  # noqa: E402
from pipeline.rawlogs import discover  # noqa: E402
from pipeline.stage import RawLog  # noqa: E402
from pipeline.stages import ingest, point, track  # noqa: E402
from sim.seeds import DEV_DEMO_SEEDS  # noqa: E402

SEED = DEV_DEMO_SEEDS[7]


@pytest.fixture(scope="module")
def sim_demo():
    """A sim press_button hand demo (external camera, 128 px) re-timed at a variable frame rate."""
    from sim.handdemo import hand_demo

    b = hand_demo("press_button", seed=SEED, image_size=128, cameras=("external",))
    rng = np.random.default_rng(SEED)
    gaps_ns = rng.integers(25, 90, len(b.t_ns)) * 1_000_000  # 11-40 fps, every frame its own gap
    gaps_ns[0] = 0
    return dataclasses.replace(b, t_ns=b.t_ns[0] + np.cumsum(gaps_ns))


def _ingest(path, kind="hand", **params):
    raw = RawLog(path, "0" * 64, kind, "demo")
    return ingest.run(ingest.IngestParams(cameras=("external",), **params), {"raw": raw})


@pytest.mark.parametrize("suffix, rotation", [(".mp4", 90), (".mov", -90), (".webm", 180), (".mkv", 0)])
def test_video_times_and_rotation_survive(tmp_path, suffix, rotation):
    rng = np.random.default_rng(0)
    upright = np.zeros((6, 48, 32, 3), np.uint8)  # portrait (H > W), the picture as the phone shows it
    upright[:, :8, :16] = [250, 40, 40]  # a red mark at the top left tells every rotation apart
    upright[:, 30:, :, 2] = rng.integers(0, 255, (6, 1, 1))
    t_ns = np.array([0, 20, 65, 100, 180, 200]) * 1_000_000
    p = write_video(tmp_path / f"demo{suffix}", upright, t_ns, rotation_deg=rotation % 360)
    with open_log(p) as src:
        assert src.format.startswith("video/")
        recs = list(src.read(src.topics()))
    got_t = np.array([r[2] for r in recs])
    assert np.abs(got_t - t_ns).max() <= 11_112  # the 1/90000 s clock: VFR kept, nothing re-timed
    img = recs[0][3]
    assert (img.width, img.height) == (32, 48)  # upright, not the coded landscape
    rgb = np.frombuffer(img.data, np.uint8).reshape(48, 32, 3)
    assert rgb[:8, :16, 0].mean() > 200 and rgb[-8:, -16:, 0].mean() < 60


def test_discovery_lists_each_declared_suffix(tmp_path):
    for name in ("a.mp4", "b.MOV", "c.webm", "d.mkv", "e.mcap", "a.json", "notes.txt"):
        (tmp_path / name).write_bytes(b"x")
    assert [e.path.name for e in discover(tmp_path)] == ["a.mp4", "b.MOV", "c.webm", "d.mkv", "e.mcap"]


def test_video_demo_ingests_like_the_mcap_and_tracks_alike(tmp_path, sim_demo):
    mp4 = write_video(tmp_path / "demo.mp4", sim_demo.frames["external"], sim_demo.t_ns)
    mc = write_mcap(tmp_path / "demo.mcap", sim_demo)
    (tmp_path / "demo.json").write_text(json.dumps({"task": "press_button", "n_subtasks": 1}))
    ep_v = _ingest(mp4, width=64, height=64)  # resized like any other log
    ep_m = _ingest(mc, width=64, height=64)
    assert ep_v.arrays["frames/external"].shape == ep_m.arrays["frames/external"].shape == (len(sim_demo.t_ns), 64, 64, 3)
    np.testing.assert_allclose(ep_v.arrays["t_ns"], ep_m.arrays["t_ns"] - ep_m.arrays["t_ns"][0], atol=11_112)
    assert ep_v.meta["task"] == "press_button" and ep_v.meta["n_subtasks"] == 1
    assert ep_v.meta["source_px"] == {"external": [128, 128]}
    assert np.abs(ep_v.arrays["frames/external"].astype(int) - ep_m.arrays["frames/external"]).mean() < 3
    tracks = []
    for ep in (ep_v, ep_m):
        pt = point.run(point.PointParams(), {"episode": ep})
        tracks.append((pt, track.run(track.TrackParams(), {"episode": ep, "point": pt})))
    (pv, tv), (pm, tm) = tracks
    assert abs(pv.meta["x_px"] - pm.meta["x_px"]) < 1 and abs(pv.meta["y_px"] - pm.meta["y_px"]) < 1
    diff = np.linalg.norm(tv.arrays["xy_px"] - tm.arrays["xy_px"], axis=1)  # (T,) px at 64 px
    motion = np.linalg.norm(tm.arrays["xy_px"] - tm.arrays["xy_px"][0], axis=1).max()
    # Both sources are lossy (JPEG in the MCAP, H.264 in the video) and the tracker is off by a few
    # px on fast hand frames either way: most frames agree exactly, and neither is closer to the truth.
    gt = sim_demo.sim["px/external"] * 64 / 128  # (T, 2) hand point, px at 64 px
    err_v, err_m = (np.linalg.norm(t.arrays["xy_px"] - gt, axis=1).mean() for t in (tv, tm))
    assert motion > 5 and np.median(diff) < 0.5, (np.median(diff), motion)
    assert abs(err_v - err_m) < 0.5, (err_v, err_m)


def test_sidecar_and_overrides(tmp_path, sim_demo):
    p = write_video(tmp_path / "d.mp4", sim_demo.frames["external"][:4], sim_demo.t_ns[:4])
    assert _ingest(p).meta["task"] is None  # no sidecar: no metadata
    meta = _ingest(p, task="press_button", n_subtasks=2).meta
    assert (meta["task"], meta["n_subtasks"]) == ("press_button", 2)
    (tmp_path / "d.json").write_text(json.dumps({"task": "cook", "n_subtasks": 3}))
    meta = _ingest(p).meta
    assert (meta["task"], meta["n_subtasks"]) == ("cook", 3)
    meta = _ingest(p, task="press_button").meta  # the flag wins over the sidecar
    assert (meta["task"], meta["n_subtasks"]) == ("press_button", 3)
    (tmp_path / "d.json").write_text(json.dumps({"task": "cook", "subtasks": 3}))
    with pytest.raises(LogError, match=r"d\.json.*unknown sidecar key.*subtasks"):
        _ingest(p)
    (tmp_path / "d.json").write_text("{not json")
    with pytest.raises(LogError, match="unreadable sidecar"):
        _ingest(p)


def test_a_video_cannot_be_a_play_log(tmp_path, sim_demo):
    p = write_video(tmp_path / "d.mp4", sim_demo.frames["external"][:3], sim_demo.t_ns[:3])
    with pytest.raises(LogError, match="joint_states"):
        _ingest(p, kind="play")


def test_damaged_video_names_the_file(tmp_path, sim_demo):
    p = write_video(tmp_path / "d.mp4", sim_demo.frames["external"], sim_demo.t_ns)
    (tmp_path / "cut.mp4").write_bytes(p.read_bytes()[:300])
    with pytest.raises(LogError, match="cut.mp4"):
        _ingest(tmp_path / "cut.mp4")
