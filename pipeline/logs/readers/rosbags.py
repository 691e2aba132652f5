"""ROS 1 ``.bag`` files and ROS 2 bag folders (db3 or mcap storage), through rosbags' AnyReader.

ROS 2 bags keep metadata records as JSON strings in ``metadata.yaml`` ``custom_data`` (under
the same names as MCAP metadata records: ``hand_demo``, ``sim``); ROS 1 bags have none.
"""
from __future__ import annotations

import json
from pathlib import Path
from typing import Iterable, Iterator

from pipeline.errors import LogError
from pipeline.logs.messages import canonical_type, from_ros
from pipeline.logs.readers import LOG_READERS
from pipeline.logs.readers.base import LogSource, Record
from schemas.contract import DEMO_METADATA_NAME

SUFFIXES = (".bag",)  # ROS 1 bag files
FOLDER_MARKERS = ("metadata.yaml",)  # a ROS 2 bag is a folder
BAG1_MAGIC = b"#ROSBAG V2.0\n"
FIX = "the bag is damaged or cut short: re-copy it, or re-record (`rosbag reindex` can repair ROS 1 bags)"


class RosbagsSource(LogSource):
    def __init__(self, path: Path):
        from rosbags.highlevel import AnyReader
        from rosbags.typesys import Stores, get_typestore

        self.path = path
        self.is2 = path.is_dir()
        default = get_typestore(Stores.ROS2_HUMBLE if self.is2 else Stores.ROS1_NOETIC)
        try:
            self._r = AnyReader([path], default_typestore=default)
            self._r.open()
        except Exception as e:  # noqa: BLE001 - truncated index, bad sqlite file, bad yaml
            raise LogError(str(path), f"unreadable bag ({type(e).__name__}: {e})", expected="a complete, indexed bag",
                           fix=FIX) from None
        self._yaml: dict = {}
        if self.is2:
            from ruamel.yaml import YAML  # a rosbags dependency

            try:
                self._yaml = (YAML(typ="safe").load((path / "metadata.yaml").read_text()) or {}).get(
                    "rosbag2_bagfile_information", {})
            except Exception as e:  # noqa: BLE001
                raise LogError(str(path / "metadata.yaml"), f"unreadable ({e})", fix=FIX) from None
            self.format = f"rosbag2/{self._yaml.get('storage_identifier', 'sqlite3')}"
        else:
            self.format = "rosbag1"

    def topics(self) -> dict[str, str]:
        return {c.topic: canonical_type(c.msgtype) for c in self._r.connections}

    def message_counts(self) -> dict[str, int]:
        out: dict[str, int] = {}
        for c in self._r.connections:
            out[c.topic] = out.get(c.topic, 0) + c.msgcount
        return out

    def metadata(self) -> dict[str, dict[str, str]]:
        if not self.is2:
            return {}
        custom = self._yaml.get("custom_data") or {}
        out = {}
        for name, text in custom.items():
            try:
                value = json.loads(text)
            except (TypeError, json.JSONDecodeError):
                value = None
            if isinstance(value, dict):
                out[name] = {str(k): str(v) for k, v in value.items()}
            elif name == DEMO_METADATA_NAME:  # ours, and unreadable: say so rather than drop the task
                raise LogError(str(self.path / "metadata.yaml"), f"custom_data {name!r} is not a JSON object: "
                               f"{str(text)[:80]!r}", expected='e.g. {"task": "open", "n_subtasks": "2"}',
                               fix="fix or remove that custom_data entry")
        return out

    def read(self, topics: Iterable[str]) -> Iterator[Record]:
        want = set(topics)
        conns = [c for c in self._r.connections if c.topic in want]
        counts = {t: 0 for t in want}
        last = None
        it = self._r.messages(connections=conns)
        while True:
            try:
                conn, t_ns, raw = next(it)
            except StopIteration:
                return
            except Exception as e:  # noqa: BLE001
                where = f"after message #{last[1]} of {last[0]}" if last else "before the first message"
                raise LogError(str(self.path), f"corrupt data {where}: {type(e).__name__}: {e}", fix=FIX) from None
            i = counts[conn.topic]
            counts[conn.topic] = i + 1
            try:
                value = from_ros(conn.msgtype, self._r.deserialize(raw, conn.msgtype))
            except Exception as e:  # noqa: BLE001
                raise LogError(str(self.path), f"cannot decode {conn.msgtype}: {type(e).__name__}: {e}",
                               topic=conn.topic, index=i, t_ns=t_ns, fix="re-record the topic") from None
            last = (conn.topic, i)
            yield conn.topic, i, int(t_ns), value

    def close(self) -> None:
        try:
            self._r.close()
        except Exception:  # noqa: BLE001 - already closed
            pass


@LOG_READERS.register("rosbags")
def open_bag(path: Path) -> RosbagsSource | None:
    if path.is_dir():
        return RosbagsSource(path) if (path / "metadata.yaml").exists() else None
    if path.suffix != ".bag":
        return None
    with open(path, "rb") as f:
        head = f.read(len(BAG1_MAGIC))
    if head != BAG1_MAGIC:
        raise LogError(str(path), "not a ROS 1 bag (bad magic)", expected="a file starting with '#ROSBAG V2.0'",
                       fix="check the file; only ROS 1 bag format 2.0 is supported")
    return RosbagsSource(path)
