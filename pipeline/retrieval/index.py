"""The retrieval index: a manifest over per-log parts, opened into flat arrays at query time.

A log-structured index, so that adding a play log never touches the rest:

- ``make_part(paths, embed, resample_step)``: one play log -> its part (schema ``index_part``):
  segment paths, the first/last/contact-frame embeddings (``visual.py``), every frame embedding (STRAP), and the paths
  re-traced at uniform arc length (``resample.py``) so queries need not resample them. A per-log
  stage, cached like any other.
- ``manifest(part_ids)``: {log_id: part object id} -> the index (schema ``index``): the sorted log
  list and each part's content address. No part is read, so appending a log costs the same at
  any index size (``bench/bench_index_scale.py``).
- ``IndexView.of(index, parts)``: the manifest plus the loaded parts -> typed flat arrays (segment
  paths as row ranges into one array, which ``sdtw.align_ranges`` takes without copying). The
  frame embeddings (STRAP only, the bulk of the bytes) are concatenated on first use.
"""

from __future__ import annotations

import hashlib

import numpy as np

from pipeline.embedding.objects import merge_brightness
from pipeline.embedding.touch import split
from pipeline.errors import HandError
from pipeline.retrieval.resample import resample
from pipeline.retrieval.visual import contact_frames
from schemas.artefact import Artefact


class IndexInputError(HandError, ValueError):
    """A paths / embedding artefact is inconsistent; the message names which and how."""


def paths_arrays(paths: Artefact, what: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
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


def make_part(paths: Artefact, embed: Artefact, what: str = "play log",
              resample_step: float = 0.0, touch: Artefact | None = None) -> dict[str, np.ndarray]:
    """One play log's share of the index (arrays of schema ``index_part``).

    ``resample_step > 0``: also the paths resampled at that arc-length step (``rs_*``), exactly
    what a query with the same ``resample_step`` would compute for these segments.
    ``touch``: the log's ``touch`` artefact, stored as ``touched`` (S, D2) and, from the touch
    schema v3 on, ``moved`` (S,).
    """
    rel, off, bounds = paths_arrays(paths, what)
    emb = _emb(embed, int(bounds[:, 1].max()) if len(bounds) else 0, what)
    out = {
        "rel_xy": rel,  # (N, 2)
        "path_offsets": off,  # (S+1,)
        "bounds": bounds,  # (S, 2)
        "emb_first": emb[bounds[:, 0]] if len(bounds) else np.zeros((0, emb.shape[1]), np.float32),  # (S, D)
        "emb_last": emb[bounds[:, 1] - 1] if len(bounds) else np.zeros((0, emb.shape[1]), np.float32),  # (S, D)
        "emb_contact": emb[contact_frames(rel, off, bounds[:, 0])],  # (S, D) lowest image point's frame
        "frame_emb": emb,  # (T, D) every frame, for STRAP
    }
    if touch is not None:
        out["touched"] = touched_of(touch, len(bounds), what)
        mv = moved_of(touch, len(bounds), what)
        if mv is not None:
            out["moved"] = mv
    if resample_step > 0:
        rs, _, hi2, frame_of = resample(rel, off[:-1], off[1:], resample_step)
        out.update(rs_xy=rs, rs_offsets=np.concatenate([[0], hi2]).astype(np.int64), rs_frame_of=frame_of)
    return out


def touched_of(touch: Artefact, n_segments: int, what: str) -> np.ndarray:
    """(S, D2) a ``touch`` artefact's histograms, checked against the paths' S segments."""
    h = np.asarray(touch.require("touch").arrays["hist"], np.float32)
    if h.ndim != 2 or len(h) != n_segments or not np.isfinite(h).all():
        raise IndexInputError(f"{what}: the touch artefact has histograms {h.shape} for {n_segments} segments "
                              "(or NaN). Fix: re-run touch on the same paths")
    return h


def moved_of(touch: Artefact, n_segments: int, what: str) -> np.ndarray | None:
    """(S,) a ``touch`` artefact's ``moved`` (first-to-last-frame colour change), checked; None before the touch schema v3."""
    if "moved" not in touch.arrays:
        return None
    m = np.asarray(touch.arrays["moved"], np.float32)
    if m.shape != (n_segments,) or not np.isfinite(m).all():
        raise IndexInputError(f"{what}: the touch artefact has moved {m.shape} for {n_segments} segments "
                              "(or NaN). Fix: re-run touch on the same paths")
    return m


def tip_parts(touched: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(S, D2) touch-stage features -> (S, D0) the wide window's part, (S, D0) the tip window's and
    (S, N_HUE + 1) the tip's brightness-merged (``objects.merge_brightness``), each contiguous."""
    wide, tip = split(touched)
    return np.ascontiguousarray(wide), np.ascontiguousarray(tip), np.ascontiguousarray(merge_brightness(tip))


def part_digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 over a part's arrays (names, dtypes, shapes, bytes): recorded in the part's meta."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        a = np.ascontiguousarray(arrays[k])
        h.update(f"{k}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def manifest(part_ids: dict[str, str]) -> dict:
    """{log_id: index_part object id} -> the index meta: sorted log ids and their parts' ids."""
    if not part_ids:
        raise IndexInputError("the index has no play logs. Fix: add play logs to [dataset].play and re-run")
    log_ids = sorted(part_ids)
    return {"log_ids": log_ids, "parts": {lid: str(part_ids[lid]) for lid in log_ids}, "n_logs": len(log_ids)}


def _cat(chunks: list[np.ndarray], dtype, width: int | None = None) -> np.ndarray:
    if chunks:
        return np.concatenate(chunks).astype(dtype, copy=False)
    return np.zeros((0,) if width is None else (0, width), dtype)


class IndexView:
    """Typed read access to the index: every part's arrays, concatenated in sorted log-id order."""

    def __init__(self, parts: dict[str, Artefact], log_ids: list[str] | None = None):
        log_ids = sorted(parts) if log_ids is None else list(log_ids)
        if not log_ids:
            raise IndexInputError("the index has no play logs. Fix: add play logs to [dataset].play and re-run")
        arrs = [parts[lid].require("index_part").arrays for lid in log_ids]
        dims = {a["frame_emb"].shape[1] for a in arrs}
        if len(dims) != 1:
            raise IndexInputError(f"play logs were embedded with different widths {sorted(dims)}. Fix: re-run embed")
        steps = {float(parts[lid].meta.get("resample_step", 0.0)) for lid in log_ids}
        self.log_ids = log_ids
        self.dim = dims.pop()
        n_rows = np.cumsum([0] + [len(a["rel_xy"]) for a in arrs])
        self.rel_xy = _cat([a["rel_xy"] for a in arrs], np.float32, 2)  # (N, 2)
        self.path_offsets = _cat([[0]] + [a["path_offsets"][1:] + n_rows[i] for i, a in enumerate(arrs)], np.int64)  # (S+1,)
        self.bounds = _cat([a["bounds"] for a in arrs], np.int64, 2)  # (S, 2) frames [start, end) in the segment's log
        self.log_index = _cat([np.full(len(a["bounds"]), i, np.int32) for i, a in enumerate(arrs)], np.int32)  # (S,)
        self.emb_first = _cat([a["emb_first"] for a in arrs], np.float32, self.dim)  # (S, D)
        self.emb_last = _cat([a["emb_last"] for a in arrs], np.float32, self.dim)  # (S, D)
        # (S, D) contact-frame embeddings; None when a part predates them (index_part v2)
        self.emb_contact = (_cat([a["emb_contact"] for a in arrs], np.float32, self.dim)
                            if all("emb_contact" in a for a in arrs) else None)
        # (S, D2) the touch stage's histograms; None unless every part has them
        self.touched = _cat([a["touched"] for a in arrs], np.float32) if all("touched" in a for a in arrs) else None
        # (S,) the touch stage's first-to-last-frame colour change; None unless every part has it
        self.moved = _cat([a["moved"] for a in arrs], np.float32) if all("moved" in a for a in arrs) else None
        self.frame_offsets = np.cumsum([0] + [len(a["frame_emb"]) for a in arrs]).astype(np.int64)  # (L+1,)
        # paths resampled at index time (one step for every part, else None: queries resample)
        self.resample_step = steps.pop() if len(steps) == 1 and all("rs_xy" in a for a in arrs) else 0.0
        self.rs_xy = self.rs_offsets = self.rs_frame_of = None
        if self.resample_step > 0:
            n_rs = np.cumsum([0] + [len(a["rs_xy"]) for a in arrs])
            self.rs_xy = _cat([a["rs_xy"] for a in arrs], np.float32, 2)  # (M, 2)
            self.rs_offsets = _cat([[0]] + [a["rs_offsets"][1:] + n_rs[i] for i, a in enumerate(arrs)], np.int64)  # (S+1,)
            self.rs_frame_of = _cat([a["rs_frame_of"] for a in arrs], np.int64, 2)  # (M, 2) original steps [from, to)
        self._arrs = arrs
        self._frame_emb = None
        self._touched_tips = None

    @classmethod
    def of(cls, index: Artefact, parts: dict[str, Artefact]) -> "IndexView":
        """The manifest ``index`` over ``parts`` ({log_id: index_part}, e.g. a stage's input)."""
        m = index.require("index", 2).meta
        missing = [lid for lid in m["log_ids"] if lid not in parts]
        if missing:
            raise IndexInputError(f"the index lists {len(missing)} play log(s) with no index part "
                                  f"({', '.join(x[:8] for x in missing[:3])}). Fix: re-run index_part and index")
        return cls(parts, m["log_ids"])

    @property
    def frame_emb(self) -> np.ndarray:
        """(F, D) every play frame's embedding (STRAP), concatenated on first use."""
        if self._frame_emb is None:
            self._frame_emb = _cat([a["frame_emb"] for a in self._arrs], np.float32, self.dim)
        return self._frame_emb

    @property
    def touched_tips(self) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """``tip_parts(touched)``, computed on first use (a process that answers queries keeps it)."""
        if self._touched_tips is None and self.touched is not None:
            self._touched_tips = tip_parts(self.touched)
        return self._touched_tips

    @property
    def n_segments(self) -> int:
        return len(self.bounds)

    @property
    def n_transitions(self) -> int:
        return len(self.rel_xy)

    def frame_rows(self, segs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Row ranges [lo, hi) of segments ``segs`` in ``frame_emb``."""
        base = self.frame_offsets[self.log_index[segs]]
        return base + self.bounds[segs, 0], base + self.bounds[segs, 1]


_OPEN: dict[tuple, IndexView] = {}  # the last index opened in this process, keyed by its parts' digests


def forget_open() -> None:
    """Drop the cached open index, so the next ``open_index`` builds a fresh view (one a caller may edit)."""
    _OPEN.clear()


def open_index(index: Artefact, parts: dict[str, Artefact]) -> IndexView:
    """``IndexView.of(index, parts)``, reused while the same parts (by content digest) are reopened:
    the retrieve stage and its recording, or many queries in one process, concatenate once."""
    key = tuple((lid, parts[lid].meta.get("digest")) for lid in index.meta.get("log_ids", []) if lid in parts)
    if key in _OPEN:
        return _OPEN[key]
    view = IndexView.of(index, parts)
    _OPEN.clear()
    if all(d for _, d in key):
        _OPEN[key] = view
    return view
