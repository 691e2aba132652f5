"""Read role topics out of a ``LogSource`` into checked arrays (shared by ingest and groundtruth).

Every check names the file, the topic, the message index and time, what was expected and
how to fix it (``pipeline.errors.LogError``). Times are the log times unless
``time_source="header"`` asks for the message header stamps.
"""
from __future__ import annotations

from typing import Mapping

import numpy as np

from pipeline.errors import LogError
from pipeline.logs.messages import Image, Joints, Vector
from pipeline.logs.readers.base import LogSource
from schemas.contract import ACCEPTED_TYPES, COMPRESSED_FORMATS, DEFAULT_TOPICS, IMAGE_ENCODINGS, RAW_IMAGE_TOPIC

def seconds(t_ns: int) -> str:
    """Exact decimal seconds of an int ns time (a float would lose the ns at 1.7e18)."""
    t_ns = int(t_ns)
    return f"{t_ns // 10**9}.{t_ns % 10**9:09d}"


REMAP = "remap it in the config, e.g. [stages.ingest.topics] \"{role}\" = \"/your/topic\""


def resolve_topic(src: LogSource, role: str, topics: Mapping[str, str], required: bool = True) -> str | None:
    """The topic that holds ``role`` (``camera.<name>``, ``joint_states``, ``action``) in this log."""
    have = src.topics()
    if role in topics:
        candidates = [topics[role]]
    elif role.startswith("camera."):
        name = role.split(".", 1)[1]
        candidates = [DEFAULT_TOPICS.get(role, f"/camera/{name}/image/compressed"), RAW_IMAGE_TOPIC.format(name=name)]
    else:
        candidates = [DEFAULT_TOPICS[role]]
    for t in candidates:
        if t in have:
            check_type(src, role, t, have[t])
            return t
    if not required:
        return None
    listed = ", ".join(sorted(have)) or "(no topics)"
    raise LogError(str(src.path), f"missing topic for role {role!r}", topic=" or ".join(candidates),
                   expected=f"one of {candidates}; the log has: {listed}", fix=REMAP.format(role=role))


def check_type(src: LogSource, role: str, topic: str, msgtype: str) -> None:
    ok = ACCEPTED_TYPES["camera" if role.startswith("camera.") else role]
    if msgtype not in ok:
        raise LogError(str(src.path), f"unknown schema {msgtype!r} for role {role!r}", topic=topic,
                       expected=f"one of {list(ok)}", fix=f"convert the topic, or {REMAP.format(role=role)}")


def _check_time(path, topic: str, i: int, t: int, prev: int | None) -> None:
    if prev is not None and t <= prev:
        what = "duplicate timestamp" if t == prev else "timestamp goes backwards"
        raise LogError(str(path), f"{what} (previous message at {seconds(prev)} s)", topic=topic, index=i, t_ns=t,
                       expected="strictly increasing times on every topic",
                       fix="re-stamp the log (e.g. drop duplicated messages), or set [stages.ingest] time_source")


def _stamp(path, topic, i, t_log, msg, time_source: str) -> int:
    if time_source == "log":
        return t_log
    if msg.stamp_ns is None:
        raise LogError(str(path), "message has no header stamp", topic=topic, index=i, t_ns=t_log,
                       expected="header.stamp set", fix="use time_source = \"log\"")
    return msg.stamp_ns


def decode_image(path, topic: str, i: int, t: int, msg: Image) -> np.ndarray:
    """Image message -> (H, W, 3) uint8 RGB."""
    import cv2

    if msg.compressed:
        fmt = msg.format.lower()
        if fmt and not any(f in fmt for f in COMPRESSED_FORMATS):
            raise LogError(str(path), f"unsupported image format {msg.format!r}", topic=topic, index=i, t_ns=t,
                           expected=f"one of {list(COMPRESSED_FORMATS)}", fix="re-encode the images as jpeg or png")
        rgb_flag = getattr(cv2, "IMREAD_COLOR_RGB", None)  # OpenCV >= 4.10 decodes straight to RGB
        flag = cv2.IMREAD_COLOR if rgb_flag is None else rgb_flag
        img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), flag) if msg.data else None
        if img is None:
            raise LogError(str(path), f"undecodable {msg.format or 'compressed'} image ({len(msg.data)} bytes)",
                           topic=topic, index=i, t_ns=t, expected="a valid jpeg or png",
                           fix="re-record this camera, or drop the damaged message")
        return img if rgb_flag is not None else cv2.cvtColor(img, cv2.COLOR_BGR2RGB)
    enc = msg.format.lower()
    ch = {"rgb8": 3, "bgr8": 3, "mono8": 1}.get(enc)
    if ch is None:
        raise LogError(str(path), f"unsupported raw image encoding {msg.format!r}", topic=topic, index=i, t_ns=t,
                       expected=f"one of {list(IMAGE_ENCODINGS)}", fix="convert the images to rgb8")
    h, w, step = msg.height, msg.width, msg.step or msg.width * ch
    if h <= 0 or w <= 0 or len(msg.data) < h * step or step < w * ch:
        raise LogError(str(path), f"raw image data ({len(msg.data)} bytes) does not match {w}x{h} {enc}, step {step}",
                       topic=topic, index=i, t_ns=t, expected="height * step bytes", fix="re-record this camera")
    img = np.frombuffer(msg.data, np.uint8, h * step).reshape(h, step)[:, : w * ch].reshape(h, w, ch)
    if enc == "bgr8":
        img = img[..., ::-1]
    elif enc == "mono8":
        img = np.repeat(img, 3, axis=2)
    return np.ascontiguousarray(img)


class CameraTrack:
    """Collects one camera topic: checked times and decoded, resized frames."""

    def __init__(self, path, topic: str, size: tuple[int, int] | None, time_source: str = "log",
                 capacity: int | None = None):
        self.path, self.topic, self.size, self.time_source = path, topic, size, time_source
        self.times: list[int] = []
        self.frames: list[np.ndarray] = []
        self.first: tuple[int, int] | None = None  # (W, H) of message #0, px
        # With the message count known (from the index), frames go straight into one (N, h, w, 3)
        # array: no second full copy at the end, which halves peak memory on long logs.
        self.capacity = capacity if size is not None and capacity else None
        self.buf: np.ndarray | None = None

    def add(self, i: int, t_log: int, msg) -> None:
        import cv2

        if not isinstance(msg, Image):
            raise LogError(str(self.path), "not an image message", topic=self.topic, index=i, t_ns=t_log,
                           expected="a camera image type")
        t = _stamp(self.path, self.topic, i, t_log, msg, self.time_source)
        _check_time(self.path, self.topic, i, t, self.times[-1] if self.times else None)
        img = decode_image(self.path, self.topic, i, t, msg)
        wh = (img.shape[1], img.shape[0])
        if self.first is None:
            self.first = wh
        elif wh != self.first:
            raise LogError(str(self.path), f"image size changed to {wh[0]}x{wh[1]}", topic=self.topic, index=i, t_ns=t,
                           expected=f"every image {self.first[0]}x{self.first[1]} like message #0",
                           fix="split the log where the camera resolution changes, or re-record")
        n = len(self.times)
        if self.capacity and n < self.capacity:
            if self.buf is None:
                self.buf = np.empty((self.capacity, self.size[1], self.size[0], 3), np.uint8)  # (N, h, w, 3)
            if wh != tuple(self.size):
                cv2.resize(img, tuple(self.size), dst=self.buf[n], interpolation=cv2.INTER_AREA)
            else:
                self.buf[n] = img
        else:  # count unknown (or the index under-counted): collect, stack at the end
            if self.size is not None and wh != tuple(self.size):
                img = cv2.resize(img, tuple(self.size), interpolation=cv2.INTER_AREA)
            self.frames.append(img)
        self.times.append(t)

    def finish(self):
        """-> t_ns (N,) int64, frames (N, h, w, 3) uint8, (W, H) source px."""
        if not self.times:
            raise LogError(str(self.path), "camera topic has no messages", topic=self.topic,
                           expected="at least one image", fix="check the recording; an empty log cannot be ingested")
        n_buf = min(len(self.times), self.capacity or 0)
        parts = ([self.buf[:n_buf]] if n_buf else []) + ([np.stack(self.frames)] if self.frames else [])
        frames = parts[0] if len(parts) == 1 else np.concatenate(parts)
        return np.asarray(self.times, np.int64), frames, self.first


class TimeTrack:
    """Only the (checked) message times of a topic; payloads are not decoded."""

    def __init__(self, path, topic: str, time_source: str = "log"):
        self.path, self.topic, self.time_source = path, topic, time_source
        self.times: list[int] = []

    def add(self, i: int, t_log: int, msg) -> None:
        t = _stamp(self.path, self.topic, i, t_log, msg, self.time_source)
        _check_time(self.path, self.topic, i, t, self.times[-1] if self.times else None)
        self.times.append(t)

    def finish(self) -> np.ndarray:
        return np.asarray(self.times, np.int64)  # (N,)


class VectorTrack:
    """A JointState or Float64MultiArray topic: rows, optional velocities, joint names.

    Rejects NaN/inf (unless ``allow_nonfinite``), a changing width or joint order, and bad times.
    """

    def __init__(self, path, topic: str, time_source: str = "log", what: str = "values", allow_nonfinite=False):
        self.path, self.topic, self.time_source, self.what = path, topic, time_source, what
        self.allow_nonfinite = allow_nonfinite
        self.times: list[int] = []
        self.rows: list[np.ndarray] = []
        self.vels: list[np.ndarray] = []
        self.names: list[str] | None = None

    def add(self, i: int, t_log: int, msg) -> None:
        path, topic, what = str(self.path), self.topic, self.what
        if isinstance(msg, Joints):
            row, vel, nm = msg.position, msg.velocity, msg.names
        elif isinstance(msg, Vector):
            row, vel, nm = msg.data, np.zeros(0), None
        else:
            raise LogError(path, f"not a {what} message", topic=topic, index=i, t_ns=t_log,
                           expected="sensor_msgs/msg/JointState or std_msgs/msg/Float64MultiArray")
        t = _stamp(self.path, topic, i, t_log, msg, "log" if isinstance(msg, Vector) else self.time_source)
        _check_time(self.path, topic, i, t, self.times[-1] if self.times else None)
        if self.rows and (len(row) != len(self.rows[0]) or (len(vel) and len(vel) != len(row))):
            raise LogError(path, f"{what} width changed to {len(row)}", topic=topic, index=i, t_ns=t,
                           expected=f"{len(self.rows[0])} values like message #0",
                           fix="re-record with a fixed joint set")
        if self.names is None:
            self.names = nm
        elif nm is not None and list(nm) != list(self.names):
            raise LogError(path, f"joint names changed to {list(nm)}", topic=topic, index=i, t_ns=t,
                           expected=f"{list(self.names)} like message #0", fix="re-record with a fixed joint order")
        if not self.allow_nonfinite:
            bad = ~np.isfinite(row) | (~np.isfinite(vel) if len(vel) else False)
            if np.any(bad):
                raise LogError(path, f"non-finite {what} (NaN or inf) at index {int(np.flatnonzero(bad)[0])}",
                               topic=topic, index=i, t_ns=t, expected="finite numbers",
                               fix="repair or drop the bad messages before ingesting")
        self.times.append(t)
        self.rows.append(row)
        self.vels.append(vel)

    def finish(self):
        """-> t_ns (N,), rows (N, D) float64, velocities (N, D) or None, names."""
        if not self.rows:
            raise LogError(str(self.path), f"{self.what} topic has no messages", topic=self.topic,
                           expected="at least one message", fix="check the recording")
        d = len(self.rows[0])
        vel = np.stack(self.vels) if d and all(len(v) == d for v in self.vels) else None
        return np.asarray(self.times, np.int64), np.stack(self.rows), vel, list(self.names or [])


def consume(src: LogSource, tracks: list) -> None:
    """One pass over the log, feeding every message to the tracks of its topic (file order)."""
    by_topic: dict[str, list] = {}
    for tr in tracks:
        by_topic.setdefault(tr.topic, []).append(tr)
    for topic, i, t, msg in src.read(by_topic):
        for tr in by_topic[topic]:
            tr.add(i, t, msg)


def interp_rows(t_src: np.ndarray, rows: np.ndarray, t_dst: np.ndarray) -> np.ndarray:
    """Linear interpolation of (N, D) rows at t_dst (M,) -> (M, D); held constant outside [t0, tN)."""
    x = (t_src - t_src[0]).astype(np.float64)
    q = (t_dst - t_src[0]).astype(np.float64)
    return np.stack([np.interp(q, x, rows[:, d]) for d in range(rows.shape[1])], 1) if rows.shape[1] else \
        np.zeros((len(t_dst), 0))


def hold_rows(t_src: np.ndarray, rows: np.ndarray, t_dst: np.ndarray) -> np.ndarray:
    """Zero-order hold: the last row at or before each t_dst (the first row before the first). (M, D)."""
    idx = np.clip(np.searchsorted(t_src, t_dst, side="right") - 1, 0, len(t_src) - 1)
    return rows[idx]


def nearest_index(t_src: np.ndarray, t_dst: np.ndarray) -> np.ndarray:
    """Index into t_src of the sample nearest each t_dst. (M,) int64."""
    j = np.clip(np.searchsorted(t_src, t_dst), 1, max(len(t_src) - 1, 1))
    if len(t_src) == 1:
        return np.zeros(len(t_dst), np.int64)
    left_closer = (t_dst - t_src[j - 1]) <= (t_src[j] - t_dst)
    return np.where(left_closer, j - 1, j).astype(np.int64)
