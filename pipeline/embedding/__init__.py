"""Image embedders for the ``embed`` stage, registered by name.

EMBEDDERS: name -> factory ``(EmbedParams) -> Embedder``; an Embedder has
``embed(frames (T, H, W, 3) uint8, kind) -> (T, D) float32`` and attributes ``pooling`` and ``dim``
(``kind``: 'play' or 'hand', for embedders that look for the effector).
``objects`` (offline default: object colours around the effector, effector masked; no weights, CPU),
``layout`` (coarse colour layout + effector position) and ``dinov2`` (transformers, local folder).
"""
from __future__ import annotations

import importlib
from typing import Any, Callable

from pipeline.errors import HandError
from pipeline.registry import Registry

EMBEDDERS: Registry[Callable[[Any], Any]] = Registry("embedder")
EMBEDDER_MODULES = {"objects": "objects", "layout": "layout", "dinov2": "dinov2"}


class EmbedderError(HandError):
    """An embedder could not be built or run (missing weights folder, bad image size)."""


def get_embedder(name: str):
    if name not in EMBEDDERS and name in EMBEDDER_MODULES:
        importlib.import_module(f"pipeline.embedding.{EMBEDDER_MODULES[name]}")
    return EMBEDDERS.get(name)
