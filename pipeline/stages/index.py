"""Stages ``index_part`` (one per play log) and ``index`` (the whole dataset).

``index_part`` extracts one play log's share -- its segment paths, the first/last-frame
embeddings the visual filter needs and every frame embedding for STRAP -- and is cached per log.
``index`` only concatenates the parts (sorted by log id), so adding a play log runs
``index_part`` for that log alone plus one cheap concatenation.
"""
from __future__ import annotations

from dataclasses import dataclass

from pipeline.retrieval.index import make_part, pack, part_digest
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import INDEX_PART, INDEX


@dataclass(frozen=True)
class IndexPartParams:
    pass


@dataclass(frozen=True)
class IndexParams:
    pass


def run_part(p: IndexPartParams, inputs) -> Artefact:
    paths, embed = inputs["paths"].require("paths"), inputs["embed"].require("embedding")
    arrays = make_part(paths, embed)
    meta = {"digest": part_digest(arrays), "n_segments": int(len(arrays["bounds"])),
            "dim": int(arrays["frame_emb"].shape[1])}
    return INDEX_PART.artefact(arrays, meta)


def run(p: IndexParams, inputs) -> Artefact:
    parts = {lid: a.require("index_part") for lid, a in inputs["parts"].items()}
    arrays, meta = pack(parts)
    return INDEX.artefact(arrays, meta)


STAGE_PART = STAGES.add(Stage("index_part", 1, IndexPartParams, INDEX_PART, run_part,
                              doc="one play log's paths + embeddings for the retrieval index"))
STAGE = STAGES.add(Stage("index", 1, IndexParams, INDEX, run, doc="concatenate the index parts"))
