"""Retrieved play windows -> a LeRobot v3.0 dataset (layout: ``schemas/lerobot.py``).

Each retrieved window [start, end) (END EXCLUSIVE) of a play episode becomes one LeRobot episode:
its joint positions (``observation.state``, rad), velocities (``observation.velocity``, rad/s),
actions, one video per camera, and the window's retrieval weight as a per-frame column
(``retrieval.weight``), so a LeRobot training loop can weight its loss like HAND's fine-tuning.
Every episode's task is the hand demo's task. Where each window came from (play log id, frames,
S-DTW cost, sub-trajectory) sits in extra ``hand/*`` columns of the episodes table.
"""
from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from pipeline.errors import ConfigError, MissingExtraError
from schemas import lerobot as F
from pipeline.export.video import write_video
from schemas.artefact import Artefact

CODEC, PIX_FMT = "h264", "yuv420p"


@dataclass
class Window:
    episode: Artefact  # a play ``episode`` artefact
    start: int  # frame, inclusive
    end: int  # frame, exclusive
    weight: float  # retrieval weight
    cost: float = float("nan")  # S-DTW cost
    query: int = 0  # the hand sub-trajectory it matched


def _pa():
    try:
        import pyarrow as pa
        import pyarrow.parquet as pq
    except ImportError:
        raise MissingExtraError("pyarrow", "lerobot", "LeRobot datasets") from None
    return pa, pq


def _column(pa, a: np.ndarray):
    """(N,) -> a plain column; (N, D) -> fixed-size lists of D (LeRobot's Sequence(length=D))."""
    if a.ndim == 1:
        return pa.array(a)
    return pa.FixedSizeListArray.from_arrays(pa.array(a.reshape(-1)), a.shape[1])


def _stats(a: np.ndarray) -> dict:
    """(N, ...) -> LeRobot stats over axis 0 (images: per channel, in [0, 1], shaped (3, 1, 1))."""
    if a.ndim == 4:  # (N, H, W, 3) uint8
        x = a.reshape(-1, 3).astype(np.float64) / 255.0
        f = lambda v: v.reshape(3, 1, 1).tolist()  # noqa: E731
    else:
        x = a.reshape(len(a), -1).astype(np.float64)
        f = lambda v: v.tolist()  # noqa: E731
    return {"min": f(x.min(0)), "max": f(x.max(0)), "mean": f(x.mean(0)), "std": f(x.std(0)), "count": [len(a)]}


def write_tasks(root: Path, tasks: list[str]) -> None:
    """meta/tasks.parquet with the task string as the (pandas) index named "task", as LeRobot writes it."""
    pa, pq = _pa()
    pandas_meta = {"index_columns": ["task"], "column_indexes": [], "columns": [
        {"name": "task_index", "field_name": "task_index", "pandas_type": "int64", "numpy_type": "int64", "metadata": None},
        {"name": "task", "field_name": "task", "pandas_type": "unicode", "numpy_type": "object", "metadata": None}],
        "creator": {"library": "pyarrow", "version": pa.__version__}, "pandas_version": "2.2.0"}
    t = pa.table({"task_index": pa.array(np.arange(len(tasks), dtype=np.int64)), "task": pa.array(tasks)})
    pq.write_table(t.replace_schema_metadata({"pandas": json.dumps(pandas_meta)}), root / F.TASKS_PATH)


def write_lerobot(out: str | os.PathLike, windows: list[Window], task: str, robot_type: str = "hand_sim") -> dict:
    """Write ``windows`` to the folder ``out`` (must not exist or be empty). Returns info.json's content."""
    pa, pq = _pa()
    root = Path(out)
    if root.exists() and any(root.iterdir()):
        raise ConfigError(f"--out {root} is not empty. Fix: pass a new folder (the export never overwrites)")
    if not windows:
        raise ConfigError("no retrieved windows to export. Fix: check that retrieval found play windows")
    first = windows[0].episode.meta
    cams = list(first["cameras"])
    fps_true = float(first["fps"])
    fps = int(round(fps_true))
    if fps < 1:
        raise ConfigError(f"play episodes run at {fps_true} fps; LeRobot needs a positive integer frame rate")
    for w in windows:
        m = w.episode.meta
        if list(m["cameras"]) != cams or abs(float(m["fps"]) - fps_true) > 0.01 * fps_true:
            raise ConfigError(f"play log {m['log_id'][:12]} has cameras {m['cameras']} at {m['fps']} fps, unlike "
                              f"the first window's {cams} at {fps_true}; one LeRobot dataset needs one layout")
        if not 0 <= w.start < w.end <= m["n_frames"]:
            raise ConfigError(f"window [{w.start}, {w.end}) lies outside play log {m['log_id'][:12]} ({m['n_frames']} frames)")
    cols: dict[str, list[np.ndarray]] = {k: [] for k in (F.STATE_KEY, F.VELOCITY_KEY, F.ACTION_KEY, F.WEIGHT_KEY,
                                                         "timestamp", "frame_index", "episode_index")}
    frames = {c: [] for c in cams}
    ep_rows, start = [], 0
    for e, w in enumerate(windows):
        a, n = w.episode.arrays, w.end - w.start
        cols[F.STATE_KEY].append(a["joint_pos_rad"][w.start:w.end].astype(np.float32))  # (n, J) rad
        cols[F.VELOCITY_KEY].append(a["joint_vel_rad_s"][w.start:w.end].astype(np.float32))  # (n, J) rad/s
        cols[F.ACTION_KEY].append(a["action"][w.start:w.end].astype(np.float32))  # (n, A)
        cols[F.WEIGHT_KEY].append(np.full(n, w.weight, np.float32))
        cols["timestamp"].append((np.arange(n) / fps).astype(np.float32))  # s from the episode start
        cols["frame_index"].append(np.arange(n, dtype=np.int64))
        cols["episode_index"].append(np.full(n, e, np.int64))
        for c in cams:
            frames[c].append(a[f"frames/{c}"][w.start:w.end])
        row = {"episode_index": e, "tasks": [task], "length": n, "data/chunk_index": 0, "data/file_index": 0,
               "dataset_from_index": start, "dataset_to_index": start + n}
        for c in cams:
            row.update({f"videos/{F.IMAGE_PREFIX}{c}/chunk_index": 0, f"videos/{F.IMAGE_PREFIX}{c}/file_index": 0,
                        f"videos/{F.IMAGE_PREFIX}{c}/from_timestamp": start / fps,
                        f"videos/{F.IMAGE_PREFIX}{c}/to_timestamp": (start + n) / fps})
        row.update({"meta/episodes/chunk_index": 0, "meta/episodes/file_index": 0, "hand/play_log": w.episode.meta["log_id"],
                    "hand/from_frame": w.start, "hand/to_frame": w.end, "hand/cost": float(w.cost),
                    "hand/query": int(w.query), "hand/weight": float(w.weight)})
        ep_rows.append(row)
        start += n
    data = {k: np.concatenate(v) for k, v in cols.items()}
    total = start
    data["index"] = np.arange(total, dtype=np.int64)
    data["task_index"] = np.zeros(total, np.int64)
    h, wd = frames[cams[0]][0].shape[1:3]
    features = {
        F.STATE_KEY: F.vector_feature(first["joint_names"]),
        F.VELOCITY_KEY: F.vector_feature(first["joint_names"]),
        F.ACTION_KEY: F.vector_feature(first["action_names"]),
        F.WEIGHT_KEY: {"dtype": "float32", "shape": [1], "names": None},
        **{F.IMAGE_PREFIX + c: F.video_feature(h, wd, fps, CODEC, PIX_FMT) for c in cams},
        **F.DEFAULT_FEATURES,
    }
    (root / "meta").mkdir(parents=True, exist_ok=True)
    order = [k for k in features if features[k]["dtype"] != "video"]
    p = root / F.DATA_PATH.format(chunk_index=0, file_index=0)
    p.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.table({k: _column(pa, data[k]) for k in order}), p)
    t_ns = (np.arange(total, dtype=np.int64) * 10**9) // fps  # one constant-rate clock over all episodes
    for c in cams:
        vid = np.concatenate(frames[c])  # (N, H, W, 3)
        write_video(root / F.VIDEO_PATH.format(video_key=F.IMAGE_PREFIX + c, chunk_index=0, file_index=0), vid, t_ns)
    ep_path = root / F.EPISODES_PATH.format(chunk_index=0, file_index=0)
    ep_path.parent.mkdir(parents=True, exist_ok=True)
    pq.write_table(pa.Table.from_pylist(ep_rows), ep_path)
    write_tasks(root, [task])
    stats = {k: _stats(data[k]) for k in order}
    stats.update({F.IMAGE_PREFIX + c: _stats(np.concatenate(frames[c])) for c in cams})
    (root / F.STATS_PATH).write_text(json.dumps(stats))
    info = {"codebase_version": F.CODEBASE_VERSION, "robot_type": robot_type, "total_episodes": len(windows),
            "total_frames": total, "total_tasks": 1, "chunks_size": F.CHUNKS_SIZE, "data_files_size_in_mb": F.DATA_FILE_MB,
            "video_files_size_in_mb": F.VIDEO_FILE_MB, "fps": fps, "splits": {"train": f"0:{len(windows)}"},
            "data_path": F.DATA_PATH, "video_path": F.VIDEO_PATH, "features": features}
    (root / F.INFO_PATH).write_text(json.dumps(info, indent=2))
    return info
