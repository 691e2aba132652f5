"""Content-addressed stores. They know bytes and keys, nothing about robots.

``open_store(url)`` picks a backend: a plain path (or ``file://``) is the local filesystem store;
other schemes (``s3://``) are registered by their backend modules.
"""
from __future__ import annotations

from stores.base import STORE_BACKENDS, Store  # noqa: F401
from stores.open import open_store  # noqa: F401
