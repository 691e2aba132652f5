"""Foxglove protobuf payloads in MCAP (foxglove.CompressedImage, foxglove.RawImage)."""
from __future__ import annotations

from typing import Any, Callable

from pipeline.logs.messages import Image
from pipeline.logs.readers.mcap import MCAP_DECODERS


def _stamp(m: Any) -> int | None:
    return m.timestamp.ToNanoseconds() if m.HasField("timestamp") else None


def _normalise(name: str, m: Any):
    if name == "foxglove.CompressedImage":
        return Image(True, m.format, bytes(m.data), stamp_ns=_stamp(m))
    if name == "foxglove.RawImage":
        return Image(False, m.encoding, bytes(m.data), int(m.width), int(m.height), int(m.step), _stamp(m))
    return None  # other Foxglove types carry nothing ingest reads


class ProtobufDecoders:
    def __init__(self) -> None:
        self._lib = None

    def decoder_for(self, message_encoding: str, schema) -> Callable[[bytes], object] | None:
        if message_encoding != "protobuf" or schema is None or schema.encoding != "protobuf":
            return None
        if self._lib is None:
            from mcap_protobuf.decoder import DecoderFactory

            self._lib = DecoderFactory()
        decode = self._lib.decoder_for(message_encoding, schema)
        if decode is None:
            return None
        name = schema.name
        return lambda data: _normalise(name, decode(data))


MCAP_DECODERS.add("protobuf", ProtobufDecoders)
