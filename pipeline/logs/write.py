"""Write a ``LogBundle`` as a ROS 2 profile MCAP (cdr), through the public ``mcap_ros2`` writer.

Topics (defaults from ``schemas.contract``; ``topics`` remaps roles, e.g.
``{"camera.external": "/cam0/jpeg", "joint_states": "/arm/joints"}``):

- per camera ``/camera/<name>/image/compressed`` (sensor_msgs/msg/CompressedImage, jpeg or png),
  or ``/camera/<name>/image_raw`` (sensor_msgs/msg/Image, rgb8) for ``image_format="raw"``;
- ``/joint_states`` (sensor_msgs/msg/JointState) and ``/action`` (std_msgs/msg/Float64MultiArray);
- every ``bundle.sim[name]`` as ``/sim/<name>`` (Float64MultiArray, one message per frame);
- metadata records ``hand_demo`` (``bundle.metadata``) and ``sim`` (labels and scene, JSON).

Every message of frame ``i`` is logged at ``t_ns[i]``. The file is written beside its
destination under a dot-name (which log discovery ignores) and renamed into place, so a
half-written log is never visible.
"""
from __future__ import annotations

import json
import os
from contextlib import contextmanager
from pathlib import Path
from typing import Iterator, Literal, Mapping

import numpy as np

from schemas.contract import (DEFAULT_TOPICS, DEMO_METADATA_NAME, RAW_IMAGE_TOPIC, SIM_METADATA_NAME, SIM_PREFIX,
                              LogBundle)

ImageFormat = Literal["jpeg", "png", "raw"]


@contextmanager
def atomic_path(path: str | os.PathLike) -> Iterator[Path]:
    """Yield a temporary path with ``path``'s name (a file or a bag folder) inside a hidden
    sibling folder; on success fsync it and rename it to ``path``, else remove it."""
    import shutil

    dest = Path(path)
    dest.parent.mkdir(parents=True, exist_ok=True)
    tmpdir = dest.parent / f".{dest.name}.tmp-{os.getpid()}"
    tmpdir.mkdir(exist_ok=True)
    tmp = tmpdir / dest.name
    try:
        yield tmp
        for f in [tmp] if tmp.is_file() else sorted(tmp.rglob("*")):
            if f.is_file():
                fd = os.open(f, os.O_RDONLY)
                try:
                    os.fsync(fd)
                finally:
                    os.close(fd)
        os.replace(tmp, dest)
    finally:
        shutil.rmtree(tmpdir, ignore_errors=True)


def camera_topic(name: str, image_format: str, topics: Mapping[str, str] | None = None) -> str:
    role = f"camera.{name}"
    if topics and role in topics:
        return topics[role]
    if image_format == "raw":
        return RAW_IMAGE_TOPIC.format(name=name)
    return DEFAULT_TOPICS.get(role, f"/camera/{name}/image/compressed")


def role_topic(role: str, topics: Mapping[str, str] | None = None) -> str:
    return (topics or {}).get(role, DEFAULT_TOPICS[role])


def encode_image(rgb: np.ndarray, image_format: str, jpeg_quality: int = 90) -> bytes:
    """(H, W, 3) uint8 RGB -> jpeg/png bytes."""
    import cv2

    ext, flags = (".jpg", [cv2.IMWRITE_JPEG_QUALITY, int(jpeg_quality)]) if image_format == "jpeg" else (".png", [])
    ok, buf = cv2.imencode(ext, np.ascontiguousarray(rgb[..., ::-1]), flags)  # OpenCV wants BGR
    if not ok:
        raise ValueError(f"OpenCV could not encode a {rgb.shape} image as {image_format}")
    return buf.tobytes()


def check_bundle(b: LogBundle) -> int:
    """Shape checks a writer needs; returns T. (Contract violations are the readers' job.)"""
    t = np.asarray(b.t_ns)
    if t.ndim != 1:
        raise ValueError(f"t_ns must be (T,), got shape {t.shape}")
    for name, f in b.frames.items():
        if f.ndim != 4 or f.shape[0] != len(t) or f.shape[-1] != 3 or f.dtype != np.uint8:
            raise ValueError(f"frames[{name!r}] must be uint8 (T={len(t)}, H, W, 3), got {f.dtype} {f.shape}")
    for name, a in b.sim.items():
        if np.asarray(a).shape[:1] != t.shape:
            raise ValueError(f"sim[{name!r}] must be (T={len(t)}, ...), got shape {np.asarray(a).shape}")
    for name in ("joint_pos_rad", "joint_vel_rad_s", "action"):
        a = getattr(b, name)
        if a is not None and (a.ndim != 2 or a.shape[0] != len(t)):
            raise ValueError(f"{name} must be (T={len(t)}, D), got {a.shape}")
    return len(t)


def sim_rows(a: np.ndarray) -> np.ndarray:
    a = np.asarray(a, np.float64)
    return a.reshape(len(a), -1)  # (T, ...) -> (T, D)


def multiarray(row: np.ndarray, label: str = "") -> dict:
    """A std_msgs/Float64MultiArray dict for a (D,) row."""
    n = int(row.shape[0])
    return {"layout": {"dim": [{"label": label, "size": n, "stride": n}], "data_offset": 0}, "data": row.tolist()}


def sim_metadata(b: LogBundle) -> dict[str, str]:
    return {"labels": json.dumps(list(b.sim_labels)), "scene": json.dumps(b.extra.get("scene", {}), sort_keys=True)}


def write_mcap(
    path: str | os.PathLike,
    bundle: LogBundle,
    *,
    image_format: ImageFormat = "jpeg",
    jpeg_quality: int = 90,
    topics: Mapping[str, str] | None = None,
    compression: Literal["zstd", "lz4", "none"] = "zstd",
    chunk_size: int = 1 << 20,  # bytes per chunk before compression
) -> Path:
    """Write ``bundle`` to ``path`` as a ROS 2 MCAP; returns the path."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    from pipeline.logs.msgdefs import MSGDEFS, header

    if image_format not in ("jpeg", "png", "raw"):
        raise ValueError(f"image_format must be 'jpeg', 'png' or 'raw', got {image_format!r}")
    n = check_bundle(bundle)
    t_ns = np.asarray(bundle.t_ns, np.int64)
    dest = Path(path)
    with atomic_path(dest) as tmp, open(tmp, "wb") as f:
        w = Writer(f, chunk_size=chunk_size, compression=CompressionType[compression.upper()])
        schemas = {k: w.register_msgdef(k, v) for k, v in MSGDEFS.items()}
        img_schema = schemas["sensor_msgs/msg/Image" if image_format == "raw" else "sensor_msgs/msg/CompressedImage"]
        cams = [(name, camera_topic(name, image_format, topics), fr) for name, fr in bundle.frames.items()]
        sims = [(SIM_PREFIX + name, name, sim_rows(a)) for name, a in bundle.sim.items()]
        jt, at = role_topic("joint_states", topics), role_topic("action", topics)
        jnames = list(bundle.joint_names) or [f"joint{j}" for j in range(_width(bundle.joint_pos_rad))]
        for i in range(n):
            t = int(t_ns[i])
            for name, topic, fr in cams:
                if image_format == "raw":
                    h, wd = fr.shape[1:3]
                    msg = {"header": header(t, name), "height": h, "width": wd, "encoding": "rgb8",
                           "is_bigendian": 0, "step": wd * 3, "data": fr[i].tobytes()}
                else:
                    msg = {"header": header(t, name), "format": image_format,
                           "data": encode_image(fr[i], image_format, jpeg_quality)}
                w.write_message(topic, img_schema, msg, log_time=t, publish_time=t, sequence=i)
            if bundle.joint_pos_rad is not None:
                vel = bundle.joint_vel_rad_s[i].tolist() if bundle.joint_vel_rad_s is not None else []
                w.write_message(jt, schemas["sensor_msgs/msg/JointState"], {
                    "header": header(t), "name": jnames, "position": bundle.joint_pos_rad[i].astype(float).tolist(),
                    "velocity": vel, "effort": []}, log_time=t, publish_time=t, sequence=i)
            if bundle.action is not None:
                w.write_message(at, schemas["std_msgs/msg/Float64MultiArray"],
                                multiarray(np.asarray(bundle.action[i], np.float64), "action"),
                                log_time=t, publish_time=t, sequence=i)
            for topic, name, rows in sims:
                w.write_message(topic, schemas["std_msgs/msg/Float64MultiArray"], multiarray(rows[i], name),
                                log_time=t, publish_time=t, sequence=i)
        if bundle.metadata:
            w.add_metadata(DEMO_METADATA_NAME, {str(k): str(v) for k, v in bundle.metadata.items()})
        if bundle.sim or bundle.sim_labels or "scene" in bundle.extra:
            w.add_metadata(SIM_METADATA_NAME, sim_metadata(bundle))
        w.finish()
    return dest


def _width(a: np.ndarray | None) -> int:
    return 0 if a is None else int(a.shape[1])


def write_vector_topics(path: str | os.PathLike, t_ns: np.ndarray, topics: Mapping[str, np.ndarray],
                        metadata: Mapping[str, Mapping[str, str]] | None = None) -> Path:
    """Write ``{topic: (T, D) rows}`` as std_msgs/Float64MultiArray topics, row i at ``t_ns[i]``, to a ROS 2
    MCAP (e.g. ``/action`` beside ``/policy/action``: `hand deploy replay`); ``metadata``: name -> record."""
    from mcap.writer import CompressionType
    from mcap_ros2.writer import Writer

    from pipeline.logs.msgdefs import MSGDEFS

    t_ns = np.asarray(t_ns, np.int64)
    rows = {k: np.asarray(v, np.float64).reshape(len(v), -1) for k, v in topics.items()}
    for k, v in rows.items():
        if len(v) != len(t_ns):
            raise ValueError(f"topic {k}: {len(v)} rows for {len(t_ns)} times")
    dest = Path(path)
    with atomic_path(dest) as tmp, open(tmp, "wb") as f:
        w = Writer(f, compression=CompressionType.ZSTD)
        schema = w.register_msgdef("std_msgs/msg/Float64MultiArray", MSGDEFS["std_msgs/msg/Float64MultiArray"])
        for i, t in enumerate(t_ns.tolist()):
            for topic, v in rows.items():
                w.write_message(topic, schema, multiarray(v[i], topic.rsplit("/", 1)[-1]), log_time=t,
                                publish_time=t, sequence=i)
        for name, rec in (metadata or {}).items():
            w.add_metadata(name, {str(k): str(v) for k, v in rec.items()})
        w.finish()
    return dest
