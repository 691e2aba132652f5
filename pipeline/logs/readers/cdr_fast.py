"""Direct CDR parsers for the two image types, the bulk of every play log.

The generic mcap_ros2 decoder walks the schema in Python (~50 us a message); these read the
fixed layout with ``struct`` and slice the pixel bytes without copying the rest. Each returns
None when the bytes do not fit the layout, and the caller falls back to the generic decoder.
Offsets are relative to the byte after the 4-byte encapsulation header, as CDR alignment is.
"""
from __future__ import annotations

import struct

from pipeline.logs.messages import Image


def _reader(data: bytes):
    if len(data) < 4 or data[1] not in (0, 1):
        return None
    end = "<" if data[1] == 1 else ">"  # CDR_LE / CDR_BE
    u32 = struct.Struct(end + "I")
    body = memoryview(data)[4:]

    def string(pos: int) -> tuple[str, int]:
        pos = (pos + 3) & ~3
        (n,) = u32.unpack_from(body, pos)
        if n < 1 or pos + 4 + n > len(body):
            raise ValueError("bad string")
        return bytes(body[pos + 4: pos + 3 + n]).decode(), pos + 4 + n  # drop the trailing NUL

    def blob(pos: int) -> bytes:
        pos = (pos + 3) & ~3
        (n,) = u32.unpack_from(body, pos)
        if pos + 4 + n > len(body):
            raise ValueError("bad sequence")
        return bytes(body[pos + 4: pos + 4 + n])

    return end, u32, body, string, blob


def _stamp(end: str, body) -> tuple[int, int]:
    sec, nsec = struct.unpack_from(end + "iI", body, 0)
    return sec * 1_000_000_000 + nsec, 8


def compressed_image(data: bytes) -> Image | None:
    """sensor_msgs/msg/CompressedImage: header (stamp, frame_id), format, data."""
    r = _reader(data)
    if r is None:
        return None
    end, _, body, string, blob = r
    try:
        t, pos = _stamp(end, body)
        _, pos = string(pos)  # frame_id
        fmt, pos = string(pos)
        return Image(True, fmt, blob(pos), stamp_ns=t or None)
    except (ValueError, struct.error, UnicodeDecodeError):
        return None


def raw_image(data: bytes) -> Image | None:
    """sensor_msgs/msg/Image: header, height, width, encoding, is_bigendian, step, data."""
    r = _reader(data)
    if r is None:
        return None
    end, u32, body, string, blob = r
    try:
        t, pos = _stamp(end, body)
        _, pos = string(pos)  # frame_id
        h, w = struct.unpack_from(end + "II", body, (pos + 3) & ~3)
        enc, pos = string(((pos + 3) & ~3) + 8)
        pos += 1  # is_bigendian (uint8)
        pos = (pos + 3) & ~3
        (step,) = u32.unpack_from(body, pos)
        return Image(False, enc, blob(pos + 4), int(w), int(h), int(step), t or None)
    except (ValueError, struct.error, UnicodeDecodeError):
        return None


FAST = {"sensor_msgs/msg/CompressedImage": compressed_image, "sensor_msgs/msg/Image": raw_image}
