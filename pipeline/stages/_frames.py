"""Shared by the point/track/embed stages: pick the tracking camera's frames from an episode."""
from __future__ import annotations

import numpy as np

from pipeline.errors import StageError
from schemas.artefact import Artefact

DEFAULT_CAMERA = "external"  # used when present and no camera is configured; else the first camera


def camera_name(ep: Artefact, camera: str) -> str:
    cams = list(ep.meta.get("cameras") or [k.split("/", 1)[1] for k in ep.arrays if k.startswith("frames/")])
    if camera:
        if camera not in cams:
            raise StageError(f"episode {ep.meta.get('log_id', '?')[:12]} has no camera {camera!r}; "
                             f"cameras: {cams}. Fix: set the stage's camera to one of them")
        return camera
    if not cams:
        raise StageError(f"episode {ep.meta.get('log_id', '?')[:12]} has no frames/<camera> array. "
                         f"Fix: re-run ingest with a camera topic in the log")
    return DEFAULT_CAMERA if DEFAULT_CAMERA in cams else cams[0]


def frames_of(ep: Artefact, camera: str) -> tuple[str, np.ndarray]:
    """-> (camera, frames (T, H, W, 3) uint8), checked."""
    cam = camera_name(ep, camera)
    key = f"frames/{cam}"
    if key not in ep.arrays:
        raise StageError(f"episode has no array {key!r}. Fix: re-run ingest")
    fr = ep.arrays[key]
    if fr.ndim != 4 or fr.shape[-1] != 3 or fr.dtype != np.uint8 or len(fr) == 0:
        raise StageError(f"{key} must be uint8 (T>0, H, W, 3), got {fr.dtype} {fr.shape}. Fix: re-run ingest")
    return cam, fr


def log_kind(ep: Artefact) -> str:
    kind = ep.meta.get("kind")
    if kind not in ("play", "hand"):
        raise StageError(f"episode meta kind must be 'play' or 'hand', got {kind!r}. Fix: re-run ingest")
    return kind
