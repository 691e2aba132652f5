"""Log readers as small factories, in the style of mcap's DecoderFactory.

Each module here registers ``factory(path) -> LogSource | None`` in ``LOG_READERS``; a factory
returns None for input that is not its own, so adding a log format means adding one file
(and one line to ``BUILTIN``). ``open_log(path)`` asks each factory in turn.

Each module also declares what dataset discovery should pick up: ``SUFFIXES`` (file endings,
e.g. ``(".mcap",)``) and ``FOLDER_MARKERS`` (a relative path whose presence makes a folder one
log, e.g. ``("metadata.yaml",)`` for a ROS 2 bag). ``log_suffixes()`` and ``is_log_folder()``
collect them, so ``pipeline.rawlogs`` hard-codes no format.
"""
from __future__ import annotations

import importlib
from pathlib import Path
from typing import Callable

from pipeline.errors import LogError
from pipeline.logs.readers.base import LogSource
from pipeline.registry import Registry

LOG_READERS: Registry[Callable[[Path], LogSource | None]] = Registry("log reader")
BUILTIN = ("pipeline.logs.readers.mcap", "pipeline.logs.readers.rosbags", "pipeline.logs.readers.video",
           "pipeline.logs.readers.lerobot")
_loaded = False


_suffixes: list[str] = []
_markers: list[str] = []


def _load() -> None:
    global _loaded
    if not _loaded:
        _loaded = True
        for m in BUILTIN:
            mod = importlib.import_module(m)
            _suffixes.extend(s.lower() for s in getattr(mod, "SUFFIXES", ()))
            _markers.extend(getattr(mod, "FOLDER_MARKERS", ()))


def log_suffixes() -> tuple[str, ...]:
    """Every file ending some reader declares, lower case, e.g. ``(".mcap", ".bag", ".mp4", ...)``."""
    _load()
    return tuple(_suffixes)


def is_log_folder(p: Path) -> bool:
    """True for a folder that is one log as a whole (a ROS 2 bag, a LeRobot dataset)."""
    _load()
    return p.is_dir() and any((p / m).exists() for m in _markers)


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
                   f"(files {', '.join(log_suffixes())}; a ROS 2 bag folder with metadata.yaml; "
                   "a LeRobot v3.0 dataset folder with meta/info.json)",
                   fix="convert the log to MCAP, or add a reader under pipeline/logs/readers/")
