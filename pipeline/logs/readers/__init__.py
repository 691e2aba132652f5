"""Log readers as small factories, in the style of mcap's DecoderFactory.

Each module here registers ``factory(path) -> LogSource | None`` in ``LOG_READERS``; a factory
returns None for input that is not its own, so adding a log format means adding one file
(and one line to ``BUILTIN``). ``open_log(path)`` asks each factory in turn.
"""
from __future__ import annotations

import importlib
from pathlib import Path
from typing import Callable

from pipeline.errors import LogError
from pipeline.logs.readers.base import LogSource
from pipeline.registry import Registry

LOG_READERS: Registry[Callable[[Path], LogSource | None]] = Registry("log reader")
BUILTIN = ("pipeline.logs.readers.mcap", "pipeline.logs.readers.rosbags")
_loaded = False


def _load() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for m in BUILTIN:
            importlib.import_module(m)


def open_log(path: str | Path) -> LogSource:
    """The first reader that accepts ``path``; a LogError naming every reader if none does."""
    _load()
    p = Path(path)
    if not p.exists():
        raise LogError(str(p), "file not found", fix="check the dataset folders in the config")
    for name in LOG_READERS:
        src = LOG_READERS.get(name)(p)
        if src is not None:
            return src
    raise LogError(str(p), "no reader accepts this file", expected=f"one of the formats {LOG_READERS.names()} "
                   "(.mcap, ROS 1 .bag, ROS 2 bag folder with metadata.yaml)",
                   fix="convert the log to MCAP, or add a reader under pipeline/logs/readers/")
