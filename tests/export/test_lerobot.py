"""LeRobot v3.0 both ways: retrieved windows out (checked against the published layout with pyarrow
and PyAV; the `lerobot` package itself cannot be installed beside torch 2.13), and a v3.0 folder
back in as a play log whose episodes equal the windows."""
from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

pa = pytest.importorskip("pyarrow")
pytest.importorskip("av")
import pyarrow.parquet as pq  # noqa: E402

from pipeline.errors import ConfigError  # noqa: E402
from pipeline.export.lerobot import Window, write_lerobot  # noqa: E402
from pipeline.logs.readers import open_log  # noqa: E402
from pipeline.logs.synthetic import synthetic_play  # noqa: E402
from pipeline.logs.write import write_mcap  # noqa: E402
from pipeline.rawlogs import discover  # noqa: E402
from pipeline.stage import RawLog  # noqa: E402
from pipeline.stages import ingest  # noqa: E402

CAMS = ("external", "over_shoulder")


@pytest.fixture(scope="module")
def exported(tmp_path_factory):
    tmp = tmp_path_factory.mktemp("lerobot")
    eps = []
    for seed in (0, 1):
        p = write_mcap(tmp / f"play{seed}.mcap", synthetic_play(seed=seed, n_frames=40, width=64, height=64, cameras=CAMS))
        eps.append(ingest.run(ingest.IngestParams(width=64, height=64, cameras=CAMS),
                              {"raw": RawLog(p, f"{seed:064d}", "play", "play")}))
    windows = [Window(eps[0], 3, 15, 2.5, cost=0.1, query=0), Window(eps[1], 20, 40, 0.5, cost=0.7, query=0),
               Window(eps[0], 30, 37, 1.0, cost=0.4, query=1)]
    info = write_lerobot(tmp / "ds", windows, "press_button")
    return tmp / "ds", windows, info


def test_layout_follows_lerobot_v3(exported):
    root, windows, info = exported
    assert json.loads((root / "meta/info.json").read_text()) == info
    assert info["codebase_version"] == "v3.0" and info["fps"] == 10
    assert info["data_path"] == "data/chunk-{chunk_index:03d}/file-{file_index:03d}.parquet"
    assert info["video_path"] == "videos/{video_key}/chunk-{chunk_index:03d}/file-{file_index:03d}.mp4"
    n = sum(w.end - w.start for w in windows)
    assert (info["total_episodes"], info["total_frames"], info["total_tasks"]) == (3, n, 1)
    assert {"timestamp", "frame_index", "episode_index", "index", "task_index"} <= set(info["features"])
    data = pq.read_table(root / "data/chunk-000/file-000.parquet")
    assert set(data.column_names) == {k for k, v in info["features"].items() if v["dtype"] != "video"}
    assert data.num_rows == n and data.schema.field("observation.state").type == pa.list_(pa.float32(), 6)
    d = data.to_pydict()
    assert d["index"] == list(range(n)) and set(d["task_index"]) == {0}
    # the retrieval weight, per frame
    w = np.asarray(d["retrieval.weight"])
    assert np.allclose(w, np.repeat([2.5, 0.5, 1.0], [12, 20, 7]))
    tasks = pq.read_table(root / "meta/tasks.parquet")
    assert tasks.to_pydict() == {"task_index": [0], "task": ["press_button"]}
    assert json.loads(tasks.schema.metadata[b"pandas"])["index_columns"] == ["task"]  # pandas reads "task" as the index
    eps = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    assert [e["length"] for e in eps] == [12, 20, 7] and all(e["tasks"] == ["press_button"] for e in eps)
    assert [(e["dataset_from_index"], e["dataset_to_index"]) for e in eps] == [(0, 12), (12, 32), (32, 39)]
    assert [(e["hand/from_frame"], e["hand/to_frame"]) for e in eps] == [(3, 15), (20, 40), (30, 37)]
    stats = json.loads((root / "meta/stats.json").read_text())
    assert np.allclose(stats["action"]["mean"], np.concatenate([wi.episode.arrays["action"][wi.start:wi.end] for wi in windows]).mean(0), atol=1e-5)


def test_videos_hold_every_episode_at_its_timestamps(exported):
    import av

    root, windows, info = exported
    eps = pq.read_table(root / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    for cam in CAMS:
        key = f"observation.images.{cam}"
        assert info["features"][key]["dtype"] == "video" and info["features"][key]["shape"] == [64, 64, 3]
        with av.open(str(root / f"videos/{key}/chunk-000/file-000.mp4")) as c:
            s = c.streams.video[0]
            assert s.codec_context.name == info["features"][key]["info"]["video.codec"]
            got = [(float(f.pts * f.time_base), f.to_ndarray(format="rgb24")) for f in c.decode(s)]
        assert len(got) == info["total_frames"]
        for e, w in zip(eps, windows):
            t0 = e[f"videos/{key}/from_timestamp"]
            k = int(round(t0 * info["fps"]))  # the episode's first frame in the file
            assert abs(got[k][0] - t0) < 1e-3
            err = np.abs(got[k][1].astype(int) - w.episode.arrays[f"frames/{cam}"][w.start]).mean()
            assert err < 4, err


def test_a_lerobot_folder_is_a_play_log(exported, tmp_path):
    root, windows, _ = exported
    (tmp_path / "a.mcap").write_bytes(b"x")
    shutil.copytree(root, tmp_path / "ds")
    assert [e.path.name for e in discover(tmp_path)] == ["a.mcap", "ds"]  # one log, not its mp4 files
    with open_log(root) as src:
        assert src.format == "lerobot/v3.0"
        assert json.loads(src.metadata()["lerobot"]["tasks"]) == ["press_button"]
    ep = ingest.run(ingest.IngestParams(width=64, height=64, cameras=CAMS), {"raw": RawLog(root, "f" * 64, "play", "play")})
    n = [w.end - w.start for w in windows]
    assert ep.meta["n_frames"] == sum(n) and ep.meta["joint_names"] == windows[0].episode.meta["joint_names"]
    want = lambda k: np.concatenate([w.episode.arrays[k][w.start:w.end] for w in windows])  # noqa: E731
    np.testing.assert_allclose(ep.arrays["joint_pos_rad"], want("joint_pos_rad"), atol=1e-6)
    np.testing.assert_allclose(ep.arrays["action"], want("action"), atol=1e-6)
    np.testing.assert_allclose(ep.arrays["joint_vel_rad_s"], want("joint_vel_rad_s"), atol=1e-5)
    for cam in CAMS:
        assert np.abs(ep.arrays[f"frames/{cam}"].astype(int) - want(f"frames/{cam}")).mean() < 4
    dt = np.diff(ep.arrays["t_ns"])
    assert np.all(dt > 0) and np.isclose(dt.max(), 2 * dt.min(), rtol=1e-3)  # one frame period at each seam


def test_export_refuses_a_non_empty_folder(exported, tmp_path):
    _, windows, _ = exported
    (tmp_path / "x").write_text("keep me")
    with pytest.raises(ConfigError, match="not empty"):
        write_lerobot(tmp_path, windows, "press_button")


def test_image_features_stored_in_the_parquet_are_read_too(exported, tmp_path):
    """Some v3.0 datasets keep camera frames as PNG bytes in the data parquet instead of videos."""
    import cv2

    root, windows, info = exported
    ds = tmp_path / "img"
    shutil.copytree(root, ds)
    key = "observation.images.external"
    frames = np.concatenate([w.episode.arrays["frames/external"][w.start:w.end] for w in windows])
    pngs = [cv2.imencode(".png", f[..., ::-1])[1].tobytes() for f in frames]  # RGB -> BGR for OpenCV
    p = ds / "data/chunk-000/file-000.parquet"
    t = pq.read_table(p)
    col = pa.array([{"bytes": b, "path": None} for b in pngs], pa.struct([("bytes", pa.binary()), ("path", pa.string())]))
    pq.write_table(t.append_column(key, col), p)
    info = json.loads((ds / "meta/info.json").read_text())
    info["features"][key] = {"dtype": "image", "shape": [64, 64, 3], "names": ["height", "width", "channels"]}
    (ds / "meta/info.json").write_text(json.dumps(info))
    shutil.rmtree(ds / f"videos/{key}")
    ep = ingest.run(ingest.IngestParams(width=64, height=64, cameras=CAMS), {"raw": RawLog(ds, "e" * 64, "play", "play")})
    np.testing.assert_array_equal(ep.arrays["frames/external"], frames)  # PNG is lossless


def test_an_older_or_broken_dataset_names_the_file_and_the_fix(exported, tmp_path):
    from pipeline.errors import LogError

    root, _, _ = exported
    ds = tmp_path / "old"
    shutil.copytree(root, ds)
    info = json.loads((ds / "meta/info.json").read_text())
    (ds / "meta/info.json").write_text(json.dumps({**info, "codebase_version": "v2.1"}))
    with pytest.raises(LogError, match=r"info\.json.*v2\.1.*v3\.0"):
        open_log(ds)
    (ds / "meta/info.json").write_text(json.dumps({k: v for k, v in info.items() if k != "features"}))
    with pytest.raises(LogError, match="observation.state"):
        open_log(ds)
