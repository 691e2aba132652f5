"""The retrieval index: every play segment's relative path and embeddings, packed flat.

Built in two steps so that adding a play log never recomputes the others:

- ``make_part(paths, embed)``: one play log -> its part (arrays of schema ``index_part``).
  A per-log stage, cached by the runner like any other.
- ``pack(parts)``: {log_id: part} -> the index (schema ``index``): concatenation only, with
  offsets. Parts are packed in sorted log-id order, so the index does not depend on the order
  logs arrived in.

``IndexView`` gives the retrieval methods typed access (segment paths as row ranges into one
flat array, which is what ``sdtw.align_ranges`` takes without copying).
"""
from __future__ import annotations

import hashlib
from dataclasses import dataclass

import numpy as np

from pipeline.errors import HandError
from schemas.artefact import Artefact


class IndexInputError(HandError, ValueError):
    """A paths / embedding artefact is inconsistent; the message names which and how."""


def _paths_arrays(paths: Artefact, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    a = paths.arrays
    for name in ("rel_xy", "offsets", "bounds"):
        if name not in a:
            raise IndexInputError(f"{what}: paths artefact lacks array {name!r}. Fix: re-run the paths stage")
    rel = np.asarray(a["rel_xy"], np.float32).reshape(-1, 2)  # (N, 2) normalised relative path
    off = np.asarray(a["offsets"], np.int64).reshape(-1)  # (S+1,)
    bounds = np.asarray(a["bounds"], np.int64).reshape(-1, 2)  # (S, 2) [start, end) frames
    if len(off) != len(bounds) + 1 or off[0] != 0 or off[-1] != len(rel) or np.any(np.diff(off) < 0):
        raise IndexInputError(
            f"{what}: paths offsets {off.tolist()[:6]}... do not split rel_xy ({len(rel)} rows) into "
            f"{len(bounds)} segments. Fix: re-run the paths stage")
    if np.any(bounds[:, 1] <= bounds[:, 0]):
        raise IndexInputError(f"{what}: a segment window [start, end) is empty or reversed. Fix: re-run segment")
    if not np.isfinite(rel).all():
        raise IndexInputError(f"{what}: rel_xy holds NaN/inf. Fix: fill lost track points in the track stage")
    return rel, off, bounds


def _emb(embed: Artefact, n_frames_min: int, what: str) -> np.ndarray:
    if "emb" not in embed.arrays:
        raise IndexInputError(f"{what}: embedding artefact lacks array 'emb'. Fix: re-run the embed stage")
    emb = np.asarray(embed.arrays["emb"], np.float32)  # (T, D)
    if emb.ndim != 2 or len(emb) < n_frames_min:
        raise IndexInputError(
            f"{what}: embedding shape {emb.shape} does not cover the segments' {n_frames_min} frames. "
            "Fix: re-run embed and paths on the same episode")
    if not np.isfinite(emb).all():
        raise IndexInputError(f"{what}: embeddings hold NaN/inf. Fix: check the embed backend")
    return emb


def make_part(paths: Artefact, embed: Artefact, what: str = "play log") -> dict[str, np.ndarray]:
    """One play log's share of the index (arrays of schema ``index_part``)."""
    rel, off, bounds = _paths_arrays(paths, what)
    emb = _emb(embed, int(bounds[:, 1].max()) if len(bounds) else 0, what)
    return {
        "rel_xy": rel,  # (N, 2)
        "path_offsets": off,  # (S+1,)
        "bounds": bounds,  # (S, 2)
        "emb_first": emb[bounds[:, 0]] if len(bounds) else np.zeros((0, emb.shape[1]), np.float32),  # (S, D)
        "emb_last": emb[bounds[:, 1] - 1] if len(bounds) else np.zeros((0, emb.shape[1]), np.float32),  # (S, D)
        "frame_emb": emb,  # (T, D) every frame, for STRAP
    }


def part_digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 over a part's arrays (names, dtypes, shapes, bytes): recorded in the index meta."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def pack(parts: dict[str, Artefact]) -> tuple[dict[str, np.ndarray], dict]:
    """{log_id: index_part artefact} -> (index arrays, index meta). Concatenation only."""
    log_ids = sorted(parts)
    if not log_ids:
        raise IndexInputError("the index has no play logs. Fix: add play logs to [dataset].play and re-run")
    dims = {parts[lid].arrays["frame_emb"].shape[1] for lid in log_ids}
    if len(dims) != 1:
        raise IndexInputError(f"play logs were embedded with different widths {sorted(dims)}. Fix: re-run embed")
    rel, offs, bounds, ef, el, fe, log_index, f_off = [], [0], [], [], [], [], [], [0]
    n_rows = 0
    for li, lid in enumerate(log_ids):
        a = parts[lid].arrays
        rel.append(a["rel_xy"])
        offs.extend((a["path_offsets"][1:] + n_rows).tolist())
        n_rows += len(a["rel_xy"])
        bounds.append(a["bounds"])
        ef.append(a["emb_first"])
        el.append(a["emb_last"])
        fe.append(a["frame_emb"])
        f_off.append(f_off[-1] + len(a["frame_emb"]))
        log_index.append(np.full(len(a["bounds"]), li, np.int32))
    arrays = {
        "rel_xy": np.concatenate(rel).astype(np.float32),
        "path_offsets": np.asarray(offs, np.int64),
        "bounds": np.concatenate(bounds).astype(np.int64),
        "emb_first": np.concatenate(ef).astype(np.float32),
        "emb_last": np.concatenate(el).astype(np.float32),
        "log_index": np.concatenate(log_index),
        "frame_emb": np.concatenate(fe).astype(np.float32),
        "frame_offsets": np.asarray(f_off, np.int64),
    }
    meta = {"log_ids": log_ids, "parts": {lid: parts[lid].meta.get("digest", "") for lid in log_ids},
            "n_segments": int(len(arrays["bounds"])), "n_transitions": int(n_rows),
            "dim": int(dims.pop())}
    return arrays, meta


@dataclass
class IndexView:
    """Typed read access to an index artefact's arrays."""

    rel_xy: np.ndarray  # (N, 2)
    path_offsets: np.ndarray  # (S+1,)
    bounds: np.ndarray  # (S, 2) frames [start, end) in the segment's log
    log_index: np.ndarray  # (S,)
    emb_first: np.ndarray  # (S, D)
    emb_last: np.ndarray  # (S, D)
    frame_emb: np.ndarray  # (F, D)
    frame_offsets: np.ndarray  # (L+1,)
    log_ids: list[str]

    @classmethod
    def of(cls, index: Artefact) -> "IndexView":
        a = index.require("index").arrays
        return cls(a["rel_xy"], a["path_offsets"], a["bounds"], a["log_index"], a["emb_first"],
                   a["emb_last"], a["frame_emb"], a["frame_offsets"], list(index.meta["log_ids"]))

    @property
    def n_segments(self) -> int:
        return len(self.bounds)

    def frame_rows(self, segs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row ranges [lo, hi) of segments ``segs`` in ``frame_emb``."""
        base = self.frame_offsets[self.log_index[segs]]
        return base + self.bounds[segs, 0], base + self.bounds[segs, 1]
