"""Every artefact's layout, with its version. Stages write these; readers check them.

Conventions (schemas/artefact.py): windows are [start, end) -- END INDICES ARE EXCLUSIVE;
units live in names; images are RGB uint8 (T, H, W, 3); log ids are content hashes.

Bump a schema's version when its layout changes, and bump the producing stage's version too.
"""
from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True)
class Schema:
    name: str
    version: int
    arrays: dict[str, str]  # array name -> "dtype (shape) meaning"
    meta: dict[str, str]  # meta key -> meaning


SCHEMAS: dict[str, Schema] = {}


def schema(name: str, version: int, arrays: dict[str, str], meta: dict[str, str]) -> Schema:
    s = Schema(name, version, arrays, meta)
    SCHEMAS[name] = s
    return s


EPISODE = schema(
    "episode", 1,
    arrays={
        "frames/<camera>": "uint8 (T, H, W, 3) RGB at the configured resolution",
        "t_ns": "int64 (T,) camera frame times, strictly increasing",
        "joint_pos_rad": "float32 (T, J) joint positions at frame times (play only)",
        "joint_vel_rad_s": "float32 (T, J) joint velocities at frame times (play only)",
        "action": "float32 (T, A) action in force at each frame (play only)",
    },
    meta={
        "log_id": "sha256 of the raw log", "kind": "'play' or 'hand'", "cameras": "list of names",
        "width": "px", "height": "px", "fps": "mean frame rate, Hz", "joint_names": "list",
        "action_names": "list", "task": "hand demos: task name or null",
        "n_subtasks": "hand demos: subtask count or null", "source_format": "reader name",
    },
)
GROUNDTRUTH = schema(
    "groundtruth", 1,
    arrays={
        "task_id": "int32 (T,) index into meta.labels per frame; -1 = idle/none",
        "px/<camera>": "float32 (T, 2) projected gripper (play) or hand (hand) pixel, x right, y down",
        "visible/<camera>": "bool (T,) whether that point is in view and unoccluded",
        "objects": "float32 (T, D) object states (layout in meta.object_names)",
    },
    meta={"labels": "list of task names", "object_names": "list", "scene": "dict: camera shift, ood, ..."},
)
POINT = schema(
    "point", 1, arrays={},
    meta={"frame": "query frame index (middle frame by default)", "x_px": "float", "y_px": "float",
          "camera": "camera name", "backend": "pointer backend", "prompt": "text prompt or null"},
)
TRACK = schema(
    "track", 1,
    arrays={"xy_px": "float32 (T, 2) pixel track, lost frames filled by interpolation",
            "visible": "bool (T,) false where the tracker lost the point (before filling)"},
    meta={"camera": "name", "width": "px", "height": "px", "query_frame": "int", "backend": "name",
          "fill": "how lost frames were filled"},
)
SEGMENT = schema(
    "segment", 1,
    arrays={"bounds": "int64 (S, 2) [start, end) frame windows covering the log"},
    meta={"method": "'velocity' | 'acceleration' | 'even'", "epsilon": "threshold with unit"},
)
PATHS = schema(
    "paths", 1,
    arrays={"rel_xy": "float32 (N, 2) p_t = (x[t+1]-x[t], y[t+1]-y[t]) / (W, H), all segments packed",
            "offsets": "int64 (S+1,) segment s is rel_xy[offsets[s]:offsets[s+1]]",
            "bounds": "int64 (S, 2) the segments' [start, end) frame windows"},
    meta={"normalised_by": "[W, H] px"},
)
EMBED = schema(
    "embedding", 1,
    arrays={"emb": "float32 (T, D) per-frame embedding of the tracking camera"},
    meta={"backend": "name", "pooling": "'cls' | 'mean' | ...", "camera": "name", "dim": "D"},
)
INDEX = schema(
    "index", 1,
    arrays={"rel_xy": "float32 (N, 2) packed paths of every play segment",
            "path_offsets": "int64 (S+1,)", "emb_first": "float32 (S, D)", "emb_last": "float32 (S, D)",
            "bounds": "int64 (S, 2) [start, end) frame window of each segment in its log",
            "log_index": "int32 (S,) index into meta.log_ids",
            "frame_emb": "float32 (F, D) all play frame embeddings (STRAP)",
            "frame_offsets": "int64 (L+1,) log l's frames are frame_emb[frame_offsets[l]:...]"},
    meta={"log_ids": "list of play log ids, sorted", "parts": "log id -> part content ids"},
)
RETRIEVED = schema(
    "retrieved", 1,
    arrays={"log_index": "int32 (K,) index into meta.log_ids", "window": "int64 (K, 2) [start, end) frames",
            "cost": "float64 (K,) S-DTW cost", "weight": "float64 (K,) in [0.01, 100]",
            "query": "int32 (K,) hand sub-trajectory index that matched"},
    meta={"log_ids": "list", "method": "retrieval method", "k": "int", "m": "int", "task": "demo task"},
)
POLICY = schema(
    "policy", 1,
    arrays={"<param>": "float32 tensors of the state dict (safetensors)"},
    meta={"config": "PolicyConfig as dict", "norm": "observation/action normalisation stats",
          "kind": "'base' | 'adapter'", "train": "training summary (steps, seconds, loss)"},
)
EVALUATION = schema(
    "evaluation", 1,
    arrays={"success": "bool (n,) per trial", "progress": "float32 (n,) partial success in [0, 1]"},
    meta={"task": "name", "method": "name", "trials": "n", "subtasks": "per-subtask successes (cook)"},
)
REPORT = schema(
    "report", 1,
    arrays={"png": "uint8 (B,) PNG file bytes (optional)"},
    meta={"json": "the report's JSON", "markdown": "a Markdown table"},
)
