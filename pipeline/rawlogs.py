"""Find raw logs in the dataset folders and identify them by content, not by path.

A log's id is the sha256 of its bytes (a ROS 2 bag folder: of its files' names and bytes).
Hashes are cached by (path, size, mtime_ns, inode) in ``<store>/state/rawhash.json``, like
DVC's state db: renaming, moving or touching a log costs one re-hash and recomputes nothing.
"""
from __future__ import annotations

import hashlib
import json
import os
import tempfile
from pathlib import Path

from pipeline.errors import ConfigError
from pipeline.stage import RawLog



def log_suffixes() -> tuple[str, ...]:
    """File endings the log readers declare (pipeline/logs/readers/*: ``SUFFIXES``)."""
    from pipeline.logs.readers import log_suffixes as declared

    return declared()


def is_bag_folder(p: Path) -> bool:
    """A folder that is one log (a reader's ``FOLDER_MARKERS``: ROS 2 bag, LeRobot dataset)."""
    from pipeline.logs.readers import is_log_folder

    return is_log_folder(p)


def discover(folder: Path) -> list[Path]:
    """Raw logs directly or recursively under ``folder``: files with a reader's suffix, log folders."""
    if not folder.exists():
        return []
    if folder.is_file():
        return [folder]
    out: list[Path] = []
    suffixes = log_suffixes()
    for root, dirs, files in os.walk(folder):
        rp = Path(root)
        if is_bag_folder(rp):
            out.append(rp)
            dirs[:] = []
            continue
        dirs[:] = sorted(d for d in dirs if not d.startswith("."))
        out.extend(rp / f for f in sorted(files) if f.lower().endswith(suffixes) and not f.startswith("."))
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
    """role -> logs sorted by id. The same content under two paths counts once (first path wins)."""
    seen: dict[str, Path] = {}
    out: dict[str, list[RawLog]] = {}
    for role, folders in folders_by_role.items():
        logs = {}
        for folder in folders:
            for p in discover(folder):
                lid = cache.log_id(p)
                if lid in seen:
                    continue
                seen[lid] = p
                logs[lid] = RawLog(p, lid, "play" if role == "play" else "hand", role)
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
