"""Backends for the ``point`` and ``track`` stages, registered by name.

POINTERS: name -> factory ``(PointParams) -> Pointer``; a Pointer has
    ``locate(frames (T, H, W, 3) uint8, frame: int, kind: str) -> Located``.
    Offline default ``colour`` (``colour_pointer.py``: no weights, CPU), ``fixed`` (a configured
    pixel), ``molmo`` (Molmo-7B-D from a local folder, GPU).
TRACKERS: name -> factory ``(TrackParams) -> Tracker``; a Tracker has
    ``track(frames (T, H, W, 3) uint8, query_frame: int, xy_px (2,), kind, appearance=None)
    -> (xy_px (T, 2), visible (T,))`` (``appearance``: the point artefact's colour model, or None)
    where lost frames hold NaN and visible=False; the stage fills them (``fill.fill_lost``).
    Offline default ``lk`` (OpenCV pyramidal Lucas-Kanade), ``cotracker3`` (torch, local checkpoint).

Pixel conventions: backends work in OpenCV's, where the centre of pixel column i is x = i. The
``point`` and ``track`` ARTEFACTS use the image-extent convention of ``sim.cameras.project`` and
Rerun: pixel i covers [i, i + 1), its centre is x = i + 0.5 (``PIXEL_CENTRE``); the stages convert.
x right, y down.
Backend modules are imported on first use, so importing this package never pulls torch/transformers.
"""
from __future__ import annotations

import importlib
from dataclasses import dataclass
from typing import Any, Callable

from pipeline.errors import HandError
from pipeline.registry import Registry

PIXEL_CENTRE = 0.5  # artefact x = backend x + PIXEL_CENTRE

POINTERS: Registry[Callable[[Any], Any]] = Registry("pointer")
TRACKERS: Registry[Callable[[Any], Any]] = Registry("tracker")

# backend name -> module that registers it (imported lazily by get_pointer / get_tracker)
POINTER_MODULES = {"colour": "colour_pointer", "fixed": "fixed", "molmo": "molmo"}
TRACKER_MODULES = {"lk": "lk", "cotracker3": "cotracker"}


class PointerError(HandError):
    """A pointer could not produce a query point (unparsable answer, target not found)."""


class TrackerError(HandError):
    """A tracker could not run (bad query, missing checkpoint)."""


@dataclass(frozen=True)
class Located:
    frame: int  # query frame index actually used
    x_px: float
    y_px: float
    prompt: str | None = None  # text prompt (molmo) or None
    note: str = ""  # how it was found, e.g. "blob area 21 px"
    appearance: dict | None = None  # colour model a tracker may reuse (colour pointer), JSON-able


def _load(reg: Registry, modules: dict[str, str], name: str):
    if name not in reg and name in modules:
        importlib.import_module(f"pipeline.tracking.{modules[name]}")
    return reg.get(name)


def get_pointer(name: str):
    return _load(POINTERS, POINTER_MODULES, name)


def get_tracker(name: str):
    return _load(TRACKERS, TRACKER_MODULES, name)
