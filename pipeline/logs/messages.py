"""Format-neutral messages: what every reader yields, whatever the encoding on disk.

Readers turn ROS 2 cdr, ROS 1, and Foxglove protobuf messages into these three shapes, so
``ingest`` never depends on how a log was written. ``stamp_ns`` is the header stamp when the
message has one (else None); the log time travels beside the message.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np


@dataclass
class Image:
    compressed: bool
    format: str  # compressed: "jpeg" / "png" (as written); raw: encoding, e.g. "rgb8", "bgr8", "mono8"
    data: bytes
    width: int = 0  # raw only, px
    height: int = 0  # raw only, px
    step: int = 0  # raw only, bytes per row
    stamp_ns: int | None = None


@dataclass
class Joints:
    names: list[str]
    position: np.ndarray  # (J,) float64 rad
    velocity: np.ndarray  # (J,) float64 rad/s, may be empty
    stamp_ns: int | None = None


@dataclass
class Vector:
    data: np.ndarray  # (D,) float64
    stamp_ns: int | None = None


def _stamp(msg: Any) -> int | None:
    h = getattr(msg, "header", None)
    if h is None:
        return None
    s = h.stamp
    ns = int(s.sec) * 1_000_000_000 + int(getattr(s, "nanosec", getattr(s, "nsec", 0)))
    return ns or None


def from_ros(msgtype: str, msg: Any):
    """A decoded ROS message (mcap_ros2 or rosbags object; same field names) -> Image/Joints/Vector.

    Returns None for types this module does not know (the caller reports the unknown schema).
    """
    t = msgtype.replace("/msg/", "/")
    if t == "sensor_msgs/CompressedImage":
        return Image(True, str(msg.format), bytes(msg.data), stamp_ns=_stamp(msg))
    if t == "sensor_msgs/Image":
        return Image(False, str(msg.encoding), bytes(msg.data), int(msg.width), int(msg.height), int(msg.step),
                     _stamp(msg))
    if t == "sensor_msgs/JointState":
        return Joints(list(msg.name), np.asarray(msg.position, np.float64), np.asarray(msg.velocity, np.float64),
                      _stamp(msg))
    if t == "std_msgs/Float64MultiArray":
        return Vector(np.asarray(msg.data, np.float64))
    return None


def canonical_type(msgtype: str) -> str:
    """ROS 1 ``pkg/Type`` and ROS 2 ``pkg/msg/Type`` -> the ROS 2 form used in the contract."""
    if "/" in msgtype and "/msg/" not in msgtype and msgtype.count("/") == 1:
        pkg, name = msgtype.split("/")
        return f"{pkg}/msg/{name}"
    return msgtype
