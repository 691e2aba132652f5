"""Write frames to a video file with PyAV (MP4/MOV/MKV: H.264; WebM: VP9).

``write_video`` keeps each frame's own time (a variable frame rate survives) and can store a
display rotation: the frames given are the upright picture, the file holds them turned the other
way plus the flag, as a phone writes a portrait clip. Used by the LeRobot export (per-camera
videos), by the tests and by anyone turning a sim log into a hand-demo video.
"""
from __future__ import annotations

import os
from fractions import Fraction
from pathlib import Path

import numpy as np

from pipeline.errors import ConfigError, MissingExtraError

TIME_BASE = Fraction(1, 90_000)  # the MPEG clock: 11.1 us resolution
CODECS = {".mp4": "libx264", ".mov": "libx264", ".mkv": "libx264", ".webm": "libvpx-vp9"}


def write_video(path: str | os.PathLike, frames: np.ndarray, t_ns: np.ndarray, *, rotation_deg: int = 0,
                crf: int = 12, pix_fmt: str = "yuv420p", codec: str | None = None) -> Path:
    """frames (T, H, W, 3) uint8 RGB upright, t_ns (T,) strictly increasing -> ``path``.

    ``rotation_deg`` (0/90/180/270, counter-clockwise as PyAV reads it back) is written as the
    display matrix; ``crf`` is the quality (0 lossless .. 51; 12 is visually lossless).
    """
    try:
        import av
    except ImportError:
        raise MissingExtraError("av", "video", "writing videos") from None
    path = Path(path)
    frames, t_ns = np.asarray(frames), np.asarray(t_ns, np.int64)
    if frames.ndim != 4 or frames.shape[-1] != 3 or frames.dtype != np.uint8:
        raise ConfigError(f"frames must be (T, H, W, 3) uint8, got {frames.shape} {frames.dtype}")
    if len(t_ns) != len(frames) or (len(t_ns) > 1 and np.any(np.diff(t_ns) <= 0)):
        raise ConfigError(f"t_ns must hold {len(frames)} strictly increasing times, got {len(t_ns)}")
    if rotation_deg % 90:
        raise ConfigError(f"rotation_deg must be a multiple of 90, got {rotation_deg}")
    codec = codec or CODECS.get(path.suffix.lower())
    if codec is None:
        raise ConfigError(f"no default codec for {path.suffix!r}; use one of {sorted(CODECS)} or pass codec=")
    k = (rotation_deg // 90) % 4
    coded = np.rot90(frames, -k, axes=(1, 2))  # (T, H', W', 3): turned back clockwise; the flag undoes it
    h, w = coded.shape[1:3]
    pts = np.round((t_ns - t_ns[0]) * TIME_BASE.denominator / 10**9).astype(np.int64)
    if len(pts) > 1 and np.any(np.diff(pts) <= 0):
        raise ConfigError("frames closer than 1/90000 s apart cannot be stored")
    fps = (len(t_ns) - 1) / ((t_ns[-1] - t_ns[0]) / 1e9) if len(t_ns) > 1 else 30.0
    path.parent.mkdir(parents=True, exist_ok=True)
    with av.open(str(path), "w") as c:
        s = c.add_stream(codec, rate=Fraction(fps).limit_denominator(1000))
        s.width, s.height, s.pix_fmt = w, h, pix_fmt
        s.time_base = s.codec_context.time_base = TIME_BASE
        s.options = {"crf": str(crf)} if codec != "libvpx-vp9" else {"crf": str(crf), "b": "0"}
        if k:
            s.set_display_rotation(90 * k)
        for i in range(len(coded)):
            fr = av.VideoFrame.from_ndarray(np.ascontiguousarray(coded[i]), format="rgb24")
            fr.pts, fr.time_base = int(pts[i]), TIME_BASE
            for p in s.encode(fr):
                c.mux(p)
        for p in s.encode():
            c.mux(p)
    return path
