"""Find raw logs in the dataset folders and identify them by content, not by path.

A log's id is the sha256 of its bytes (a ROS 2 bag folder: of its files' names and bytes).
Hashes are cached by (path, size, mtime_ns, inode) in ``<store>/state/rawhash.json``, like
DVC's state db: renaming, moving or touching a log costs one re-hash and recomputes nothing.
"""
from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import tempfile
from pathlib import Path
from typing import NamedTuple

from pipeline.errors import ConfigError, LogError
from pipeline.stage import RawLog


def log_suffixes() -> tuple[str, ...]:
    """File endings the log readers declare (pipeline/logs/readers/*: ``SUFFIXES``)."""
    from pipeline.logs.readers import log_suffixes as declared

    return declared()


class Entry(NamedTuple):
    """One thing found in a dataset folder: a log, or an entry that cannot be read (``error`` says why)."""

    path: Path
    error: str | None = None


def is_bag_folder(p: Path) -> bool:
    """A folder that is one log (a reader's ``FOLDER_MARKERS``: ROS 2 bag, LeRobot dataset)."""
    from pipeline.logs.readers import is_log_folder

    return is_log_folder(p)


def _bag_chunks(p: Path) -> list[str]:
    """Names in ``p`` that only a ROS 2 bag has: sqlite3 chunks (*.db3). A bag's MCAP chunks need no
    rule here: each one is a complete MCAP file, found and read as a log of its own."""
    try:
        return sorted(n for n in os.listdir(p) if n.endswith((".db3", ".db3.zstd")))
    except OSError:
        return []


def _bad(p: Path, problem: str, fix: str) -> Entry:
    return Entry(p, str(LogError(str(p), problem, fix=fix)))


def _check_file(p: Path) -> Entry:
    """A log file that can be opened, or why not (dangling or looping symlink, FIFO, no permission)."""
    try:
        st = p.stat()
    except FileNotFoundError:
        target = os.readlink(p) if p.is_symlink() else "?"
        return _bad(p, f"dangling symlink (points at {target}, which does not exist)",
                    "restore the target or delete the link")
    except OSError as e:
        if e.errno == errno.ELOOP:
            return _bad(p, "symlink loop (the link points, directly or not, at itself)", "delete or repoint the link")
        return _bad(p, f"cannot read ({e.strerror})", "check the file and its permissions")
    if not stat.S_ISREG(st.st_mode):
        kind = "a folder" if stat.S_ISDIR(st.st_mode) else "a FIFO" if stat.S_ISFIFO(st.st_mode) else "not a file"
        return _bad(p, f"{kind}, not a log file (and not a ROS 2 bag folder: no metadata.yaml)",
                    "replace it with the log file, or rename it")
    if not os.access(p, os.R_OK):
        return _bad(p, "permission denied", f"chmod a+r {p}")
    return Entry(p)


def _walk(d: Path, out: list[Entry], seen: set[tuple[int, int]]) -> None:
    st = d.stat()
    if (st.st_dev, st.st_ino) in seen:  # a symlinked folder seen already (or a loop of folder links)
        return
    seen.add((st.st_dev, st.st_ino))
    if is_bag_folder(d):
        out.append(Entry(d))
        return
    if chunks := _bag_chunks(d):
        out.append(_bad(d, f"looks like a ROS 2 bag folder (has {chunks[0]}) but has no metadata.yaml",
                        f"restore metadata.yaml (`ros2 bag reindex {d}` rebuilds it), or move the chunks out"))
        return
    try:
        names = sorted(n for n in os.listdir(d) if not n.startswith("."))
    except OSError as e:
        out.append(_bad(d, f"cannot list folder ({e.strerror}); logs in it are left out", f"chmod a+rx {d}"))
        return
    suffixes = log_suffixes()
    for n in names:
        p = d / n
        if p.is_dir():  # follows symlinks; False for a dangling or looping link
            if n.lower().endswith(suffixes) and not is_bag_folder(p) and not _bag_chunks(p):
                out.append(_check_file(p))
            else:
                _walk(p, out, seen)
        elif n.lower().endswith(suffixes):
            out.append(_check_file(p))


def discover(folder: Path) -> list[Entry]:
    """Entries directly or recursively under ``folder``: files with a reader's suffix, log folders, and the
    entries that look like logs but cannot be read (each with its one-line error). Symlinked folders
    are followed once; hidden names (a writer's temporary files) are skipped."""
    if not os.path.lexists(folder):
        return []
    if not folder.is_dir():
        return [_check_file(folder)]
    out: list[Entry] = []
    _walk(folder, out, set())
    return sorted(out)


def _hash_file(p: Path, h=None) -> str:
    h = h or hashlib.sha256()
    with p.open("rb") as f:
        while chunk := f.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()


class HashCache:
    def __init__(self, path: Path):
        self.path = path
        try:
            self.data: dict[str, list] = json.loads(path.read_text())
        except (FileNotFoundError, json.JSONDecodeError):
            self.data = {}
        self.dirty = False

    def _stamp(self, p: Path) -> list:
        if p.is_dir():
            files = sorted(f for f in p.rglob("*") if f.is_file())
            return [[str(f.relative_to(p)), f.stat().st_size, f.stat().st_mtime_ns, f.stat().st_ino] for f in files]
        st = p.stat()
        return [st.st_size, st.st_mtime_ns, st.st_ino]

    def log_id(self, p: Path) -> str:
        key = str(p.resolve())
        stamp = self._stamp(p)
        hit = self.data.get(key)
        if hit and hit[0] == stamp:
            return hit[1]
        if p.is_dir():
            h = hashlib.sha256()
            for f in sorted(f for f in p.rglob("*") if f.is_file()):
                h.update(str(f.relative_to(p)).encode() + b"\0")
                h.update(bytes.fromhex(_hash_file(f)))
            digest = h.hexdigest()
        else:
            digest = _hash_file(p)
        self.data[key] = [stamp, digest]
        self.dirty = True
        return digest

    def save(self) -> None:
        if not self.dirty:
            return
        self.path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.path.parent, prefix=".rawhash.")
        with os.fdopen(fd, "w") as f:
            json.dump(self.data, f)
        os.replace(tmp, self.path)
        self.dirty = False


def collect(folders_by_role: dict[str, list[Path]], cache: HashCache) -> dict[str, list[RawLog]]:
    """role -> logs sorted by id. The same content under two paths counts once (first path wins).

    An entry that cannot be read becomes a RawLog with ``error`` set and an id derived from its
    path, so the runner reports it as a failed log instead of stopping or leaving it out."""
    seen: dict[str, Path] = {}
    out: dict[str, list[RawLog]] = {}
    for role, folders in folders_by_role.items():
        kind = "play" if role == "play" else "hand"
        logs = {}
        for folder in folders:
            for p, error in discover(folder):
                if error is None:
                    try:
                        lid = cache.log_id(p)
                    except (OSError, RuntimeError) as e:  # vanished, unreadable or I/O error while hashing
                        error = str(LogError(str(p), f"cannot read ({getattr(e, 'strerror', None) or e})",
                                             fix="check the file and its permissions"))
                if error is not None:
                    lid = hashlib.sha256(b"unreadable\0" + str(p).encode()).hexdigest()
                    logs[lid] = RawLog(p, lid, kind, role, error=error)
                    continue
                if lid in seen:
                    continue
                seen[lid] = p
                logs[lid] = RawLog(p, lid, kind, role)
        out[role] = [logs[k] for k in sorted(logs)]
    cache.save()
    return out


def check_folders(folders_by_role: dict[str, list[Path]]) -> None:
    for role, folders in folders_by_role.items():
        for f in folders:
            if not f.exists():
                raise ConfigError(
                    f"dataset.{role} folder {f} does not exist. Fix: create it, point [dataset] {role} "
                    f"at your logs, or pass --{role} DIR"
                )
