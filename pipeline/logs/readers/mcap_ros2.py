"""ROS 2 cdr payloads in MCAP, decoded by the public mcap_ros2 decoder and normalised."""
from __future__ import annotations

from typing import Callable

from pipeline.logs.messages import from_ros
from pipeline.logs.readers.cdr_fast import FAST
from pipeline.logs.readers.mcap import MCAP_DECODERS


class Ros2Decoders:
    def __init__(self) -> None:
        self._lib = None

    def decoder_for(self, message_encoding: str, schema) -> Callable[[bytes], object] | None:
        if message_encoding != "cdr" or schema is None or schema.encoding != "ros2msg":
            return None
        if self._lib is None:
            from mcap_ros2.decoder import DecoderFactory

            self._lib = DecoderFactory()
        decode = self._lib.decoder_for(message_encoding, schema)
        if decode is None:
            return None
        name = schema.name
        fast = FAST.get(name)
        if fast is not None:  # images: read the fixed layout directly, the generic walk as fallback
            return lambda data: fast(data) or from_ros(name, decode(data))
        return lambda data: from_ros(name, decode(data))


MCAP_DECODERS.add("ros2", Ros2Decoders)
