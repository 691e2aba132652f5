"""Video files (.mp4 .mov .webm .mkv) as hand-demo logs, decoded with PyAV.

A video is one camera: its frames come out on ``/camera/<first camera>/image_raw`` as rgb8
``Image`` messages, so ingest treats them like any other log (checked times, resized frames).

- Times are the stream's presentation times (pts x time_base, exact in ns), so a variable
  frame rate is kept as recorded.
- The display matrix (a phone's rotation flag) is applied: a portrait clip comes out upright.
  PyAV gives it per frame as ``VideoFrame.rotation``, counter-clockwise degrees.
- ``NAME.json`` beside ``NAME.mp4``, if present, holds the demo metadata: ``{"task": "press_button",
  "n_subtasks": 1}`` (both optional), returned as the ``hand_demo`` record like an MCAP's.

Play logs need joints and actions, so a video can only be a hand demo.
"""
from __future__ import annotations

import json
from fractions import Fraction
from pathlib import Path
from typing import Iterable, Iterator

import numpy as np

from pipeline.errors import LogError, MissingExtraError
from pipeline.logs.messages import Image
from pipeline.logs.readers import LOG_READERS
from pipeline.logs.readers.base import LogSource, Record
from schemas.contract import CAMERAS, DEMO_METADATA_KEYS, DEMO_METADATA_NAME, RAW_IMAGE_TOPIC

SUFFIXES = (".mp4", ".mov", ".webm", ".mkv")
TOPIC = RAW_IMAGE_TOPIC.format(name=CAMERAS[0])  # the tracking camera's raw image topic
FIX = "re-export the video (e.g. H.264 in MP4), or check that the file is complete"


def _av():
    try:
        import av
    except ImportError:
        raise MissingExtraError("av", "video", "reading video hand demos") from None
    return av


def sidecar_metadata(path: Path) -> dict[str, str]:
    """``NAME.json`` beside the video -> ``{"task": ..., "n_subtasks": "3"}`` (strings, like MCAP metadata)."""
    side = path.with_suffix(".json")
    if not side.exists():
        return {}
    try:
        d = json.loads(side.read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise LogError(str(side), f"unreadable sidecar ({e})", expected='JSON like {"task": "press_button"}',
                       fix="fix or delete the sidecar") from None
    bad = sorted(set(d) - set(DEMO_METADATA_KEYS)) if isinstance(d, dict) else ["(not an object)"]
    if bad:
        raise LogError(str(side), f"unknown sidecar key(s) {bad}", expected=f"an object with keys {list(DEMO_METADATA_KEYS)}",
                       fix="remove the other keys")
    return {k: str(v) for k, v in d.items() if v is not None}


def upright(rgb: np.ndarray, rotation_deg: float, path: Path, index: int) -> np.ndarray:
    """(H, W, 3) coded frame -> the frame as displayed: turned ``rotation_deg`` counter-clockwise."""
    k = round(rotation_deg / 90.0)
    if abs(rotation_deg - 90 * k) > 1e-3:
        raise LogError(str(path), f"display rotation {rotation_deg} degrees is not a multiple of 90",
                       topic=TOPIC, index=index, expected="0, 90, 180 or 270 degrees", fix=FIX)
    return np.ascontiguousarray(np.rot90(rgb, k % 4))  # np.rot90 turns counter-clockwise


class VideoSource(LogSource):
    def __init__(self, path: Path):
        av = _av()
        self.path = path
        try:
            self._c = av.open(str(path))
        except Exception as e:  # noqa: BLE001 - any demuxer failure means no readable video
            raise LogError(str(path), f"unreadable video ({type(e).__name__}: {e})", fix=FIX) from None
        if not self._c.streams.video:
            self._c.close()
            raise LogError(str(path), "no video stream", expected="one video stream", fix=FIX)
        self._stream = self._c.streams.video[0]
        self.format = f"video/{self._c.format.name.split(',')[0]}/{self._stream.codec_context.name}"

    def topics(self) -> dict[str, str]:
        return {TOPIC: "sensor_msgs/msg/Image"}

    def message_counts(self) -> dict[str, int] | None:
        n = int(self._stream.frames or 0)  # 0 when the container does not say (webm, mkv)
        return {TOPIC: n} if n > 0 else None

    def metadata(self) -> dict[str, dict[str, str]]:
        meta = sidecar_metadata(self.path)
        return {DEMO_METADATA_NAME: meta} if meta else {}

    def read(self, topics: Iterable[str]) -> Iterator[Record]:
        if TOPIC not in set(topics):
            return
        s = self._stream
        s.thread_type = "AUTO"
        t0: int | None = None
        try:
            for i, fr in enumerate(self._c.decode(s)):
                pts = fr.pts if fr.pts is not None else fr.best_effort_timestamp
                if pts is None:
                    raise LogError(str(self.path), "frame has no presentation time", topic=TOPIC, index=i,
                                   expected="timestamped frames", fix=FIX)
                t_ns = int(Fraction(pts) * Fraction(fr.time_base or s.time_base) * 10**9)  # exact, ns
                t0 = t_ns if t0 is None else t0
                rgb = upright(fr.to_ndarray(format="rgb24"), float(fr.rotation or 0), self.path, i)  # (H, W, 3)
                h, w = rgb.shape[:2]
                yield TOPIC, i, t_ns - t0, Image(False, "rgb8", rgb.tobytes(), w, h, 3 * w)
        except LogError:
            raise
        except Exception as e:  # noqa: BLE001 - corrupt packets, cut-off file
            raise LogError(str(self.path), f"cannot decode the video ({type(e).__name__}: {e})", topic=TOPIC,
                           fix=FIX) from None

    def close(self) -> None:
        self._c.close()


@LOG_READERS.register("video")
def open_video(path: Path) -> VideoSource | None:
    if not (path.is_file() and path.suffix.lower() in SUFFIXES):
        return None
    return VideoSource(path)
