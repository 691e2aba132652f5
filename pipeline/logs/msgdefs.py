"""ROS 2 message definitions (the public ``.msg`` text, with dependencies) for the writers.

The concatenated form (``===`` separator, ``MSG: pkg/Type`` headers) is what ROS 2 MCAP
schemas carry, so readers without ROS installed can decode the cdr payloads.
"""
from __future__ import annotations

_SEP = "=" * 80 + "\n"
_TIME = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n"
_HEADER = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n"


def _with_header(body: str) -> str:
    return "std_msgs/Header header\n" + body + _SEP + _HEADER + _SEP + _TIME


MSGDEFS: dict[str, str] = {
    "sensor_msgs/msg/CompressedImage": _with_header("string format\nuint8[] data\n"),
    "sensor_msgs/msg/Image": _with_header(
        "uint32 height\nuint32 width\nstring encoding\nuint8 is_bigendian\nuint32 step\nuint8[] data\n"
    ),
    "sensor_msgs/msg/JointState": _with_header(
        "string[] name\nfloat64[] position\nfloat64[] velocity\nfloat64[] effort\n"
    ),
    "std_msgs/msg/Float64MultiArray": (
        "std_msgs/MultiArrayLayout layout\nfloat64[] data\n" + _SEP
        + "MSG: std_msgs/MultiArrayLayout\nstd_msgs/MultiArrayDimension[] dim\nuint32 data_offset\n" + _SEP
        + "MSG: std_msgs/MultiArrayDimension\nstring label\nuint32 size\nuint32 stride\n"
    ),
}


def header(t_ns: int, frame_id: str = "") -> dict:
    """A std_msgs/Header as the dynamic cdr encoder takes it."""
    return {"stamp": {"sec": int(t_ns // 1_000_000_000), "nanosec": int(t_ns % 1_000_000_000)}, "frame_id": frame_id}
