"""Local filesystem store: the default backend.

Writes go to ``tmp/`` first, are fsynced, then renamed into place, so a reader (or a process
killed with -9 at any moment) never sees a partial object or record. Objects are made
read-only; putting an existing object does nothing. Run-key locks use ``flock`` and are
released by the kernel if the holder dies.
"""
from __future__ import annotations

import errno
import fcntl
import json
import os
import tempfile
from contextlib import contextmanager
from pathlib import Path
from typing import Any, Iterator

from pipeline.errors import StoreError
from stores.base import STORE_BACKENDS, Store, check_key, sha256_hex


class LocalStore(Store):
    def __init__(self, root: str | os.PathLike):
        self.root = Path(root).expanduser().absolute()
        self.url = str(self.root)
        for sub in ("objects", "records", "failures", "refs", "tmp", "locks"):
            (self.root / sub).mkdir(parents=True, exist_ok=True)

    # -- atomic write --------------------------------------------------------------------
    def _write_atomic(self, dest: Path, data: bytes, readonly: bool = False) -> None:
        dest.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=self.root / "tmp", prefix=dest.name[:16] + ".")
        try:
            with os.fdopen(fd, "wb") as f:
                f.write(data)
                f.flush()
                os.fsync(f.fileno())
            if readonly:
                os.chmod(tmp, 0o444)
            os.replace(tmp, dest)
        except BaseException:
            try:
                os.unlink(tmp)
            except OSError:
                pass
            raise
        dfd = os.open(dest.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)

    @staticmethod
    def _fan(base: Path, key: str) -> Path:
        return base / key[:2] / key[2:]

    # -- objects --------------------------------------------------------------------------
    def put(self, data: bytes) -> str:
        oid = sha256_hex(data)
        dest = self._fan(self.root / "objects", oid)
        if not dest.exists():
            self._write_atomic(dest, data, readonly=True)
        return oid

    def get(self, oid: str) -> bytes:
        check_key(oid)
        try:
            return self._fan(self.root / "objects", oid).read_bytes()
        except FileNotFoundError:
            raise StoreError(f"object {oid} not in store {self.root}. Fix: re-run `hand run`") from None

    def has(self, oid: str) -> bool:
        return self._fan(self.root / "objects", oid).exists()

    def iter_objects(self) -> Iterator[str]:
        base = self.root / "objects"
        for d in sorted(base.iterdir()):
            if d.is_dir() and len(d.name) == 2:
                for f in sorted(d.iterdir()):
                    yield d.name + f.name

    def object_age_s(self, oid: str) -> float | None:
        import time

        try:
            return time.time() - self._fan(self.root / "objects", check_key(oid)).stat().st_mtime
        except FileNotFoundError:
            return None

    def delete_object(self, oid: str) -> None:
        p = self._fan(self.root / "objects", check_key(oid))
        try:
            os.chmod(p, 0o644)
            p.unlink()
        except FileNotFoundError:
            pass

    # -- records ----------------------------------------------------------------------------
    def put_record(self, key: str, record: dict[str, Any]) -> None:
        dest = self._fan(self.root / "records", check_key(key))
        if not dest.exists():
            self._write_atomic(dest, json.dumps(record, sort_keys=True, indent=1).encode(), readonly=True)

    def get_record(self, key: str) -> dict[str, Any] | None:
        p = self._fan(self.root / "records", key)
        try:
            return json.loads(p.read_bytes())
        except FileNotFoundError:
            return None
        except json.JSONDecodeError as e:
            raise StoreError(f"record {p} is not valid JSON ({e}). Fix: delete it and re-run") from None

    def iter_records(self) -> Iterator[tuple[str, dict[str, Any]]]:
        base = self.root / "records"
        for d in sorted(base.iterdir()):
            if d.is_dir():
                for f in sorted(d.iterdir()):
                    yield d.name + f.name, json.loads(f.read_bytes())

    # -- failures / refs ---------------------------------------------------------------------
    def put_failure(self, key: str, failure: dict[str, Any]) -> None:
        self._write_atomic(self._fan(self.root / "failures", check_key(key)), json.dumps(failure, indent=1).encode())

    def get_failure(self, key: str) -> dict[str, Any] | None:
        try:
            return json.loads(self._fan(self.root / "failures", key).read_bytes())
        except FileNotFoundError:
            return None

    def clear_failure(self, key: str) -> None:
        try:
            self._fan(self.root / "failures", key).unlink()
        except FileNotFoundError:
            pass

    def _ref_path(self, name: str) -> Path:
        safe = name.replace("/", "%2F")
        if not safe or safe.startswith("."):
            raise StoreError(f"bad ref name {name!r}")
        return self.root / "refs" / safe

    def set_ref(self, name: str, value: str) -> None:
        p = self._ref_path(name)
        try:
            if p.read_text() == value:
                return
        except FileNotFoundError:
            pass
        self._write_atomic(p, value.encode())

    def get_ref(self, name: str) -> str | None:
        try:
            return self._ref_path(name).read_text()
        except FileNotFoundError:
            return None

    @contextmanager
    def lock(self, key: str) -> Iterator[None]:
        path = self.root / "locks" / check_key(key)
        fd = os.open(path, os.O_RDWR | os.O_CREAT, 0o644)
        try:
            fcntl.flock(fd, fcntl.LOCK_EX)
            yield
        finally:
            try:
                fcntl.flock(fd, fcntl.LOCK_UN)
            finally:
                os.close(fd)

    def clean_tmp(self, min_age_s: float = 900.0) -> int:
        """Remove leftovers of killed writers (never visible to readers anyway). Files younger
        than ``min_age_s`` may belong to a writer that is still running, so they stay."""
        import time

        n = 0
        for f in (self.root / "tmp").iterdir():
            try:
                if time.time() - f.stat().st_mtime < min_age_s:
                    continue
                os.chmod(f, 0o644)
                f.unlink()
                n += 1
            except OSError as e:
                if e.errno != errno.ENOENT:
                    raise
        return n


@STORE_BACKENDS.register("local")
def _local_factory(url: str) -> LocalStore | None:
    if "://" in url and not url.startswith("file://"):
        return None
    return LocalStore(url[len("file://"):] if url.startswith("file://") else url)
