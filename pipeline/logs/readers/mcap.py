"""MCAP files, whatever their message encoding.

The container is read here (with chunk CRCs validated); message payloads are decoded by the
factories in ``MCAP_DECODERS`` -- ``mcap_ros2.py`` (cdr) and ``mcap_protobuf.py`` (Foxglove
protobuf) -- each ``decoder_for(message_encoding, schema) -> decode | None``, mcap's own
DecoderFactory protocol. A new encoding is one more file registering one more factory class;
each file gets fresh instances (the library factories cache types by per-file schema id).
"""
from __future__ import annotations

import importlib
from pathlib import Path
from typing import Any, Callable, Iterable, Iterator

from pipeline.errors import LogError
from pipeline.logs.extract import seconds
from pipeline.logs.readers import LOG_READERS
from pipeline.logs.readers.base import LogSource, Record
from pipeline.registry import Registry

SUFFIXES = (".mcap",)  # what dataset discovery picks up for this reader
MAGIC = b"\x89MCAP0\r\n"
MCAP_DECODERS: Registry[Any] = Registry("MCAP message decoder")
BUILTIN_DECODERS = ("pipeline.logs.readers.mcap_ros2", "pipeline.logs.readers.mcap_protobuf")
FIX_TRUNCATED = "the recording was cut short or damaged: re-copy or re-export it (`mcap recover` can salvage it)"


def _decoders() -> list[Any]:
    for m in BUILTIN_DECODERS:
        importlib.import_module(m)
    return [MCAP_DECODERS.get(n)() for n in MCAP_DECODERS]


class McapSource(LogSource):
    def __init__(self, path: Path):
        from mcap.reader import SeekingReader

        self.path = path
        self._f = open(path, "rb")
        size = self._f.seek(0, 2)
        self._f.seek(max(size - len(MAGIC), 0))
        if size < 2 * len(MAGIC) or self._f.read(len(MAGIC)) != MAGIC:
            self._f.close()
            raise LogError(str(path), f"truncated MCAP: the file ({size} bytes) does not end with the MCAP magic",
                           expected="a complete MCAP file ending in a footer and the magic bytes", fix=FIX_TRUNCATED)
        self._f.seek(0)
        try:
            self._reader = SeekingReader(self._f, validate_crcs=True)
            summary = self._reader.get_summary()
        except Exception as e:  # noqa: BLE001 - any failure here means no readable footer/summary
            self._f.close()
            raise LogError(str(path), f"truncated or corrupt MCAP: no readable footer/summary "
                           f"({type(e).__name__}: {e})",
                           expected="a complete MCAP file ending in a footer and the magic bytes",
                           fix=FIX_TRUNCATED) from None
        if summary is None:
            self._f.close()
            raise LogError(str(path), "MCAP has no summary section",
                           expected="an indexed MCAP (summary + chunk indexes)",
                           fix="re-write it with an indexing writer, e.g. `mcap recover in.mcap -o out.mcap`")
        self._summary = summary
        self._factories = _decoders()
        self._decode: dict[int, Callable[[bytes], object] | None] = {}
        encs = {c.message_encoding for c in summary.channels.values()}
        self.format = "mcap/" + "+".join(sorted(encs)) if encs else "mcap"

    def topics(self) -> dict[str, str]:
        out = {}
        for c in self._summary.channels.values():
            s = self._summary.schemas.get(c.schema_id)
            out[c.topic] = s.name if s else f"<{c.message_encoding} without schema>"
        return out

    def message_counts(self) -> dict[str, int]:
        st = self._summary.statistics
        counts = st.channel_message_counts if st else {}
        return {c.topic: counts.get(cid, 0) for cid, c in self._summary.channels.items()}

    def metadata(self) -> dict[str, dict[str, str]]:
        try:
            return {m.name: dict(m.metadata) for m in self._reader.iter_metadata()}
        except Exception as e:  # noqa: BLE001
            raise LogError(str(self.path), f"metadata records unreadable ({type(e).__name__}: {e})",
                           fix=FIX_TRUNCATED) from None

    def _decoder(self, channel) -> Callable[[bytes], object] | None:
        if channel.id not in self._decode:
            schema = self._summary.schemas.get(channel.schema_id)
            fn = None
            for fac in self._factories:
                fn = fac.decoder_for(channel.message_encoding, schema)
                if fn is not None:
                    break
            self._decode[channel.id] = fn
        return self._decode[channel.id]

    def _raw(self, channel_ids: set[int]) -> Iterator[tuple[Any, Any]]:
        """(chunk index or None, Message) in file order, one chunk in memory at a time.

        (mcap's ``iter_messages(log_time_order=False)`` would decompress every chunk before
        yielding the first message, and log-time order would hide out-of-order stamps.)
        """
        from mcap.data_stream import ReadDataStream
        from mcap.reader import NonSeekingReader
        from mcap.records import Chunk, Message
        from mcap.stream_reader import breakup_chunk

        chunks = sorted(self._summary.chunk_indexes, key=lambda c: c.chunk_start_offset)
        if not chunks:  # unchunked file: stream it linearly
            self._f.seek(0)
            topics = [c.topic for i, c in self._summary.channels.items() if i in channel_ids]
            for _, _, msg in NonSeekingReader(self._f, validate_crcs=True).iter_messages(topics, log_time_order=False):
                yield None, msg
            return
        for ci in chunks:
            if ci.message_index_offsets and not channel_ids & set(ci.message_index_offsets):
                continue  # the chunk holds none of the wanted channels
            self._cur = ci
            self._f.seek(ci.chunk_start_offset + 1 + 8)  # skip opcode (1 byte) and record length (8)
            chunk = Chunk.read(ReadDataStream(self._f))
            for rec in breakup_chunk(chunk, validate_crc=True):
                if isinstance(rec, Message) and rec.channel_id in channel_ids:
                    yield ci, rec

    def read(self, topics: Iterable[str]) -> Iterator[Record]:
        want = set(topics)
        channels = {i: c for i, c in self._summary.channels.items() if c.topic in want}
        counts = {t: 0 for t in want}
        last: tuple[str, int, int] | None = None
        it = self._raw(set(channels))
        while True:
            try:
                _, msg = next(it)
            except StopIteration:
                return
            except Exception as e:  # noqa: BLE001 - CRC mismatch, bad compression, cut-off chunk
                where = f"after message #{last[1]} of {last[0]} (t={seconds(last[2])} s)" if last else \
                    "before the first message"
                raise LogError(str(self.path), f"corrupt chunk {self._chunk_at()} {where}: {type(e).__name__}: {e}",
                               expected="chunks whose CRC and compression check out", fix=FIX_TRUNCATED) from None
            channel = channels[msg.channel_id]
            schema = self._summary.schemas.get(channel.schema_id)
            i = counts[channel.topic]
            counts[channel.topic] = i + 1
            dec = self._decoder(channel)
            if dec is None:
                sname, senc = (schema.name, schema.encoding) if schema else (None, None)
                raise LogError(str(self.path), f"no decoder for message encoding {channel.message_encoding!r} "
                               f"(schema {sname!r}, encoding {senc!r})",
                               topic=channel.topic, index=i, t_ns=msg.log_time,
                               expected="cdr (ROS 2) or protobuf (Foxglove) messages",
                               fix="convert the topic, or add a decoder under pipeline/logs/readers/")
            try:
                value = dec(msg.data)
            except LogError:
                raise
            except Exception as e:  # noqa: BLE001
                raise LogError(str(self.path), f"cannot decode {schema.name if schema else '?'}: "
                               f"{type(e).__name__}: {e}", topic=channel.topic, index=i, t_ns=msg.log_time,
                               expected="a message matching its schema",
                               fix="re-record or re-export the topic") from None
            last = (channel.topic, i, msg.log_time)
            yield channel.topic, i, msg.log_time, value

    def _chunk_at(self) -> str:
        c = getattr(self, "_cur", None)
        if c is None:
            return "(unchunked data)"
        span = f"{seconds(c.message_start_time)}..{seconds(c.message_end_time)}"
        return f"at byte {c.chunk_start_offset} (messages t={span} s)"

    def close(self) -> None:
        self._f.close()


@LOG_READERS.register("mcap")
def open_mcap(path: Path) -> McapSource | None:
    if not path.is_file():
        return None
    with open(path, "rb") as f:
        if f.read(len(MAGIC)) != MAGIC:
            return None
    return McapSource(path)
