"""The store interface and the backend factory.

Layout, for every backend (paths are keys in object stores):
- ``objects/ab/cdef...``  immutable bytes, addressed by sha256 hex of their content;
- ``records/ab/cdef...``  immutable JSON run records, addressed by the run key;
- ``failures/ab/...``     the last failure of a run key (mutable, deleted on success);
- ``refs/<name>``         small mutable pointers, e.g. the latest run key of (node, log).
A record is written only after every object it names, so a visible record is always whole.
"""
from __future__ import annotations

import hashlib
import json
from abc import ABC, abstractmethod
from contextlib import contextmanager
from typing import Any, Callable, Iterator

from pipeline.errors import StoreError
from pipeline.registry import Registry

# scheme -> factory(url) -> Store; the factory returns None for URLs that are not its own.
STORE_BACKENDS: Registry[Callable[[str], "Store | None"]] = Registry("store backend")


def sha256_hex(data: bytes) -> str:
    return hashlib.sha256(data).hexdigest()


def check_key(key: str) -> str:
    if len(key) != 64 or any(c not in "0123456789abcdef" for c in key):
        raise StoreError(f"not a sha256 key: {key!r}. Fix: pass a 64-character hex key (see `hand status`)")
    return key


class Store(ABC):
    """Bytes by content id, JSON records by run key, and small refs."""

    url: str

    # -- objects ---------------------------------------------------------------------------
    @abstractmethod
    def put(self, data: bytes) -> str:
        """Store ``data``; return its sha256 hex. Idempotent: an existing object is untouched."""

    @abstractmethod
    def get(self, oid: str) -> bytes: ...

    @abstractmethod
    def has(self, oid: str) -> bool: ...

    @abstractmethod
    def iter_objects(self) -> Iterator[str]: ...

    @abstractmethod
    def delete_object(self, oid: str) -> None: ...

    # -- records (immutable, keyed by run key) ---------------------------------------------
    @abstractmethod
    def put_record(self, key: str, record: dict[str, Any]) -> None: ...

    @abstractmethod
    def get_record(self, key: str) -> dict[str, Any] | None: ...

    @abstractmethod
    def iter_records(self) -> Iterator[tuple[str, dict[str, Any]]]: ...

    # -- failures and refs (mutable) -------------------------------------------------------
    @abstractmethod
    def put_failure(self, key: str, failure: dict[str, Any]) -> None: ...

    @abstractmethod
    def get_failure(self, key: str) -> dict[str, Any] | None: ...

    @abstractmethod
    def clear_failure(self, key: str) -> None: ...

    @abstractmethod
    def set_ref(self, name: str, value: str) -> None: ...

    @abstractmethod
    def get_ref(self, name: str) -> str | None: ...

    @contextmanager
    def lock(self, key: str) -> Iterator[None]:
        """Exclusive lock on a run key across processes (best effort on remote backends)."""
        yield

    # -- derived helpers -------------------------------------------------------------------
    def get_json(self, oid: str) -> Any:
        return json.loads(self.get(oid))

    def verify(self, progress: Callable[[int], None] | None = None) -> list[str]:
        """Re-hash every object; return the ids of corrupt ones."""
        bad = []
        for oid in self.iter_objects():
            try:
                ok = sha256_hex(self.get(oid)) == oid
            except StoreError:
                ok = False
            if not ok:
                bad.append(oid)
            if progress:
                progress(1)
        return bad

    def referenced(self) -> set[str]:
        refs: set[str] = set()
        for _, rec in self.iter_records():
            for oid in (rec.get("objects") or {}).values():
                if oid:
                    refs.add(oid)
        return refs

    def object_age_s(self, oid: str) -> float | None:
        """Seconds since the object was written, where the backend knows it cheaply (else None)."""
        return None

    def gc(self, dry_run: bool = False, min_age_s: float = 0.0) -> list[str]:
        """Delete objects that no record references; return their ids.

        Objects younger than ``min_age_s`` are kept: a running task writes its outputs before
        the record that references them, so a fresh unreferenced object may be in flight.
        """
        keep = self.referenced()
        dead = [oid for oid in self.iter_objects() if oid not in keep]
        if min_age_s > 0:
            dead = [oid for oid in dead if (self.object_age_s(oid) or float("inf")) >= min_age_s]
        if not dry_run:
            for oid in dead:
                self.delete_object(oid)
        return dead
