"""What a reader returns: a ``LogSource`` that lists topics and metadata and yields messages."""
from __future__ import annotations

from abc import ABC, abstractmethod
from pathlib import Path
from typing import Iterable, Iterator

# (topic, index of the message on that topic, log time ns, Image | Joints | Vector)
Record = tuple[str, int, int, object]


class LogSource(ABC):
    format: str  # e.g. "mcap/cdr", "mcap/protobuf", "rosbag1", "rosbag2/sqlite3"
    path: Path

    @abstractmethod
    def topics(self) -> dict[str, str]:
        """topic -> message type (ROS 2 form, ``sensor_msgs/msg/Image``, or ``foxglove.RawImage``)."""

    @abstractmethod
    def metadata(self) -> dict[str, dict[str, str]]:
        """Named metadata records, e.g. ``{"hand_demo": {"task": ..., "n_subtasks": "3"}}``."""

    @abstractmethod
    def read(self, topics: Iterable[str]) -> Iterator[Record]:
        """Messages on ``topics``, in file order per topic, decoded and normalised.

        Raises LogError for corrupt data (naming the topic and the last good message).
        """

    def message_counts(self) -> dict[str, int] | None:
        """topic -> number of messages, when the index says so cheaply (else None)."""
        return None

    def close(self) -> None:
        pass

    def __enter__(self) -> "LogSource":
        return self

    def __exit__(self, *exc) -> None:
        self.close()
