"""The log contract, machine-readable. The prose version is schemas/LOG_CONTRACT.md.

Roles are what the pipeline needs; topics are where a lab's logs keep them. Every dataset may
remap roles to its own topic names (``[stages.ingest.topics]`` in the config).
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np

CONTRACT_VERSION = 1

CAMERAS = ("external", "over_shoulder")  # default camera names; the first is the tracking camera

# role -> default topic. Cameras accept either the compressed or the raw topic.
DEFAULT_TOPICS: dict[str, str] = {
    "camera.external": "/camera/external/image/compressed",
    "camera.over_shoulder": "/camera/over_shoulder/image/compressed",
    "joint_states": "/joint_states",
    "action": "/action",
}
RAW_IMAGE_TOPIC = "/camera/{name}/image_raw"  # alternative to .../image/compressed
SIM_PREFIX = "/sim/"  # reserved: simulator ground truth, scoring only, never a method input

# Accepted message types per role (schema names as they appear in MCAP / bags).
ACCEPTED_TYPES: dict[str, tuple[str, ...]] = {
    "camera": (
        "sensor_msgs/msg/CompressedImage",  # format "jpeg" or "png"
        "sensor_msgs/msg/Image",  # encodings rgb8, bgr8, mono8
        "foxglove.CompressedImage",
        "foxglove.RawImage",
    ),
    "joint_states": ("sensor_msgs/msg/JointState",),
    "action": ("std_msgs/msg/Float64MultiArray", "sensor_msgs/msg/JointState"),
}
IMAGE_ENCODINGS = ("rgb8", "bgr8", "mono8")
COMPRESSED_FORMATS = ("jpeg", "png")

# MCAP metadata record (name "hand_demo") for hand-demo logs; all keys optional.
DEMO_METADATA_NAME = "hand_demo"
DEMO_METADATA_KEYS = ("task", "n_subtasks")
# MCAP metadata record (name "sim") beside the /sim/ topics: JSON strings "labels" (task names that
# /sim/task_id indexes) and "scene" (an object). In ROS 2 bags: metadata.yaml custom_data.
SIM_METADATA_NAME = "sim"


@dataclass
class LogBundle:
    """Everything one log holds, in memory, as the writers take it and simulators produce it.

    Play logs fill every field; hand-demo logs fill ``frames``/``t_ns`` and ``metadata`` only.
    ``sim`` holds ground truth written under ``/sim/``: name -> (T, ...) float array aligned to
    ``t_ns`` (e.g. ``"gripper_px/external"`` (T, 2) pixels, ``"task_id"`` (T,)), plus
    ``sim_labels`` (the list of task names that ``task_id`` indexes).
    """

    t_ns: np.ndarray  # (T,) int64, strictly increasing, camera frame times
    frames: dict[str, np.ndarray]  # camera name -> (T, H, W, 3) uint8 RGB
    joint_names: list[str] = field(default_factory=list)
    joint_pos_rad: np.ndarray | None = None  # (T, J) float
    joint_vel_rad_s: np.ndarray | None = None  # (T, J) float
    action: np.ndarray | None = None  # (T, A) float; action sent at frame t
    action_names: list[str] = field(default_factory=list)
    metadata: dict[str, str] = field(default_factory=dict)  # e.g. {"task": ..., "n_subtasks": "3"}
    sim: dict[str, np.ndarray] = field(default_factory=dict)
    sim_labels: list[str] = field(default_factory=list)
    extra: dict[str, Any] = field(default_factory=dict)
