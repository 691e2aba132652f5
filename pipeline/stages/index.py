"""Stages ``index_part`` (one per play log) and ``index`` (the manifest over them).

``index_part`` extracts one play log's share -- its segment paths (raw and resampled), the
first/last/contact-frame embeddings and the touched colours (stage ``touch``) the visual filter needs and every frame embedding for STRAP -- and
is cached per log. ``index`` lists the parts' content addresses without reading them, so adding a
play log runs ``index_part`` for that log alone plus a manifest whose cost does not grow with the
bytes already indexed. ``retrieve`` opens the parts (``pipeline.retrieval.index.IndexView``).
"""
from __future__ import annotations

from dataclasses import dataclass

from pipeline.config import check
from pipeline.retrieval.index import make_part, manifest, part_digest
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import INDEX_PART, INDEX


@dataclass(frozen=True)
class IndexPartParams:
    # Paths re-traced at this arc-length step at index time (resample.py), so a query with the same
    # [stages.retrieve] resample_step does not resample its candidates (half a 1M-transition query).
    # A query with another step still works: it resamples at query time. 0 = store raw paths only.
    resample_step: float = 0.02

    def __post_init__(self):
        check(self.resample_step >= 0, f"resample_step must be >= 0 (0 = off), got {self.resample_step}")


@dataclass(frozen=True)
class IndexParams:
    pass


def run_part(p: IndexPartParams, inputs) -> Artefact:
    paths, embed = inputs["paths"].require("paths"), inputs["embed"].require("embedding")
    touch = inputs.get("touch")  # the touch stage's histograms (optional input)
    arrays = make_part(paths, embed, resample_step=p.resample_step, touch=touch)
    meta = {"digest": part_digest(arrays), "n_segments": int(len(arrays["bounds"])),
            "n_transitions": int(len(arrays["rel_xy"])), "dim": int(arrays["frame_emb"].shape[1]),
            "resample_step": float(p.resample_step)}
    return INDEX_PART.artefact(arrays, meta)


def run(p: IndexParams, inputs) -> Artefact:
    """``inputs["parts"]``: {log_id: index_part object id} (the node does not load them)."""
    return INDEX.artefact({}, manifest(dict(inputs["parts"])))


STAGE_PART = STAGES.add(Stage("index_part", 4, IndexPartParams, INDEX_PART, run_part,
                              doc="one play log's paths (raw and resampled) + embeddings for the retrieval index"))
STAGE = STAGES.add(Stage("index", 2, IndexParams, INDEX, run,
                         doc="the manifest of the index parts (their content addresses, sorted by log id)"))


def in_memory(parts: dict[str, Artefact]) -> Artefact:
    """The manifest over parts held in memory (tests, benchmarks): each part named by its digest."""
    return run(IndexParams(), {"parts": {lid: "digest:" + a.meta["digest"] for lid, a in parts.items()}})
