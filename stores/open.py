"""``open_store(url)``: the first registered backend that accepts the URL.

The backends import ``stores.base`` (the interface and the registry); this module imports the
backends. ``stores.base`` imports no backend, so there is no import cycle.
"""
from __future__ import annotations

import stores.local  # noqa: F401 - registers "local" (plain paths, file://)
from pipeline.errors import StoreError
from stores.base import STORE_BACKENDS, Store

try:
    import stores.s3  # noqa: F401 - registers "s3" (s3://); its client library is imported on use
except ImportError:  # pragma: no cover - s3.py imports only the standard library at load time
    pass


def open_store(url: str) -> Store:
    for name in STORE_BACKENDS:
        store = STORE_BACKENDS.get(name)(url)
        if store is not None:
            return store
    raise StoreError(f"no store backend accepts {url!r}; backends: {STORE_BACKENDS.names()}")
