"""Writers for the other accepted encodings (tests use them to prove every reader).

- ``write_foxglove_mcap``: Foxglove protobuf MCAP (``foxglove.CompressedImage`` /
  ``foxglove.RawImage``) via mcap-protobuf-support. Cameras and metadata only: joint states and
  actions have no accepted protobuf type, so a play log in this encoding is camera-only.
- ``write_rosbag1``: a ROS 1 ``.bag`` via rosbags.
- ``write_rosbag2``: a ROS 2 bag folder via rosbags, storage ``sqlite3`` (db3) or ``mcap``.
  Metadata (``hand_demo``, ``sim``) goes into ``metadata.yaml`` ``custom_data`` as JSON.

Topic names and message layout follow ``pipeline.logs.write`` (same defaults, same remapping).
"""
from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Literal, Mapping

import numpy as np

from pipeline.logs.write import (atomic_path, camera_topic, check_bundle, encode_image, role_topic, sim_metadata,
                                 sim_rows)
from schemas.contract import DEMO_METADATA_NAME, SIM_METADATA_NAME, SIM_PREFIX, LogBundle


def write_foxglove_mcap(path: str | os.PathLike, bundle: LogBundle, *, image_format: str = "jpeg",
                        jpeg_quality: int = 90, topics: Mapping[str, str] | None = None) -> Path:
    from foxglove_schemas_protobuf.CompressedImage_pb2 import CompressedImage
    from foxglove_schemas_protobuf.RawImage_pb2 import RawImage
    from mcap_protobuf.writer import Writer

    n = check_bundle(bundle)
    dest = Path(path)
    with atomic_path(dest) as tmp, open(tmp, "wb") as f:
        w = Writer(f)
        for i in range(n):
            t = int(bundle.t_ns[i])
            for name, fr in bundle.frames.items():
                topic = camera_topic(name, image_format, topics)
                if image_format == "raw":
                    h, wd = fr.shape[1:3]
                    msg = RawImage(frame_id=name, width=wd, height=h, encoding="rgb8", step=wd * 3,
                                   data=fr[i].tobytes())
                else:
                    msg = CompressedImage(frame_id=name, format=image_format,
                                          data=encode_image(fr[i], image_format, jpeg_quality))
                msg.timestamp.FromNanoseconds(t)
                w.write_message(topic, msg, log_time=t, publish_time=t, sequence=i)
        if bundle.metadata:
            w._writer.add_metadata(DEMO_METADATA_NAME, {str(k): str(v) for k, v in bundle.metadata.items()})
        if bundle.sim or bundle.sim_labels:
            w._writer.add_metadata(SIM_METADATA_NAME, sim_metadata(bundle))
        w.finish()
    return dest


def _messages(bundle: LogBundle, ts, image_format: str, jpeg_quality: int, topics, ros1: bool):
    """Yield (topic, msgtype, t_ns, message object) in log order, as rosbags types."""
    T = ts.types
    Time, Header = T["builtin_interfaces/msg/Time"], T["std_msgs/msg/Header"]

    def hdr(t: int, frame: str = "") -> object:
        stamp = Time(sec=t // 1_000_000_000, nanosec=t % 1_000_000_000)
        return Header(seq=0, stamp=stamp, frame_id=frame) if ros1 else Header(stamp=stamp, frame_id=frame)

    dim = T["std_msgs/msg/MultiArrayDimension"]
    layout = T["std_msgs/msg/MultiArrayLayout"]

    def arr(row: np.ndarray, label: str):
        return T["std_msgs/msg/Float64MultiArray"](
            layout=layout(dim=[dim(label=label, size=len(row), stride=len(row))], data_offset=0),
            data=np.asarray(row, np.float64))

    jnames = list(bundle.joint_names) or [f"joint{j}" for j in range(bundle.joint_pos_rad.shape[1])] \
        if bundle.joint_pos_rad is not None else []
    for i in range(len(bundle.t_ns)):
        t = int(bundle.t_ns[i])
        for name, fr in bundle.frames.items():
            topic = camera_topic(name, image_format, topics)
            if image_format == "raw":
                h, w = fr.shape[1:3]
                msg = T["sensor_msgs/msg/Image"](header=hdr(t, name), height=h, width=w, encoding="rgb8",
                                                 is_bigendian=0, step=w * 3, data=fr[i].reshape(-1))
                yield topic, "sensor_msgs/msg/Image", t, msg
            else:
                data = np.frombuffer(encode_image(fr[i], image_format, jpeg_quality), np.uint8)
                msg = T["sensor_msgs/msg/CompressedImage"](header=hdr(t, name), format=image_format, data=data)
                yield topic, "sensor_msgs/msg/CompressedImage", t, msg
        if bundle.joint_pos_rad is not None:
            vel = bundle.joint_vel_rad_s[i] if bundle.joint_vel_rad_s is not None else np.zeros(0)
            msg = T["sensor_msgs/msg/JointState"](header=hdr(t), name=jnames,
                                                  position=np.asarray(bundle.joint_pos_rad[i], np.float64),
                                                  velocity=np.asarray(vel, np.float64), effort=np.zeros(0))
            yield role_topic("joint_states", topics), "sensor_msgs/msg/JointState", t, msg
        if bundle.action is not None:
            yield role_topic("action", topics), "std_msgs/msg/Float64MultiArray", t, arr(bundle.action[i], "action")
        for name, a in bundle.sim.items():
            yield SIM_PREFIX + name, "std_msgs/msg/Float64MultiArray", t, arr(sim_rows(a)[i], name)


def write_rosbag1(path: str | os.PathLike, bundle: LogBundle, *, image_format: str = "jpeg",
                  jpeg_quality: int = 90, topics: Mapping[str, str] | None = None) -> Path:
    """A ROS 1 bag. ROS 1 bags have no metadata records: hand-demo metadata is not carried."""
    from rosbags.rosbag1 import Writer
    from rosbags.typesys import Stores, get_typestore

    check_bundle(bundle)
    ts = get_typestore(Stores.ROS1_NOETIC)
    dest = Path(path)
    with atomic_path(dest) as tmp:
        with Writer(tmp) as w:
            conns: dict[str, object] = {}
            for topic, msgtype, t, msg in _messages(bundle, ts, image_format, jpeg_quality, topics, ros1=True):
                if topic not in conns:
                    conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
                w.write(conns[topic], t, ts.serialize_ros1(msg, msgtype))
    return dest


def write_rosbag2(path: str | os.PathLike, bundle: LogBundle, *, storage: Literal["sqlite3", "mcap"] = "sqlite3",
                  image_format: str = "jpeg", jpeg_quality: int = 90, topics: Mapping[str, str] | None = None) -> Path:
    """A ROS 2 bag folder (``metadata.yaml`` + one db3 or mcap file)."""
    from rosbags.rosbag2 import StoragePlugin, Writer
    from rosbags.typesys import Stores, get_typestore

    check_bundle(bundle)
    ts = get_typestore(Stores.ROS2_HUMBLE)
    plugin = {"sqlite3": StoragePlugin.SQLITE3, "mcap": StoragePlugin.MCAP}[storage]
    dest = Path(path)
    with atomic_path(dest) as tmp:
        with Writer(tmp, version=9, storage_plugin=plugin) as w:
            conns: dict[str, object] = {}
            for topic, msgtype, t, msg in _messages(bundle, ts, image_format, jpeg_quality, topics, ros1=False):
                if topic not in conns:
                    conns[topic] = w.add_connection(topic, msgtype, typestore=ts)
                w.write(conns[topic], t, ts.serialize_cdr(msg, msgtype))
            if bundle.metadata:
                w.set_custom_data(DEMO_METADATA_NAME, json.dumps({str(k): str(v) for k, v in bundle.metadata.items()}))
            if bundle.sim or bundle.sim_labels:
                w.set_custom_data(SIM_METADATA_NAME, json.dumps(sim_metadata(bundle)))
    return dest
