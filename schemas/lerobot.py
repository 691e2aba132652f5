"""The LeRobot v3.0 dataset layout, as published in huggingface/lerobot (``lerobot/datasets``).

    meta/info.json                                   codebase_version "v3.0", fps, features, totals, path templates
    meta/stats.json                                  per feature min / max / mean / std / count
    meta/tasks.parquet                               one row per task: index "task" (the string), column task_index
    meta/episodes/chunk-000/file-000.parquet         one row per episode: length, tasks, where its rows and video spans are
    data/chunk-000/file-000.parquet                  one row per frame
    videos/{video_key}/chunk-000/file-000.mp4        each camera's frames, the episodes one after another

Every frame row carries ``timestamp`` (s from its episode's start), ``frame_index`` (in the episode),
``episode_index``, ``index`` (in the dataset) and ``task_index``. Feature shapes (1,) are plain
columns; longer ones fixed-size lists. Only the names and the layout live here.
"""
from __future__ import annotations

CODEBASE_VERSION = "v3.0"
INFO_PATH = "meta/info.json"
STATS_PATH = "meta/stats.json"
TASKS_PATH = "meta/tasks.parquet"
CHUNK_FILE = "chunk-{chunk_index:03d}/file-{file_index:03d}"
EPISODES_PATH = "meta/episodes/" + CHUNK_FILE + ".parquet"
DATA_PATH = "data/" + CHUNK_FILE + ".parquet"
VIDEO_PATH = "videos/{video_key}/" + CHUNK_FILE + ".mp4"
CHUNKS_SIZE = 1000  # files per chunk folder (LeRobot's default)
DATA_FILE_MB, VIDEO_FILE_MB = 100, 200  # LeRobot's default file size limits

DEFAULT_FEATURES = {
    "timestamp": {"dtype": "float32", "shape": [1], "names": None},
    "frame_index": {"dtype": "int64", "shape": [1], "names": None},
    "episode_index": {"dtype": "int64", "shape": [1], "names": None},
    "index": {"dtype": "int64", "shape": [1], "names": None},
    "task_index": {"dtype": "int64", "shape": [1], "names": None},
}

# Our names <-> LeRobot's usual feature keys
STATE_KEY = "observation.state"  # joint positions, rad
VELOCITY_KEY = "observation.velocity"  # joint velocities, rad/s
ACTION_KEY = "action"
IMAGE_PREFIX = "observation.images."  # + camera name
WEIGHT_KEY = "retrieval.weight"  # HAND's per-frame loss weight (the window's retrieval weight)


def video_feature(height: int, width: int, fps: int, codec: str, pix_fmt: str) -> dict:
    return {"dtype": "video", "shape": [height, width, 3], "names": ["height", "width", "channels"],
            "info": {"video.height": height, "video.width": width, "video.codec": codec, "video.pix_fmt": pix_fmt,
                     "video.is_depth_map": False, "video.fps": fps, "video.channels": 3, "has_audio": False}}


def vector_feature(names: list[str], dtype: str = "float32") -> dict:
    return {"dtype": dtype, "shape": [len(names)], "names": list(names)}
