"""Toy upstream stages for the index tests: raw file bytes -> synthetic paths / embedding."""
from __future__ import annotations

import zlib
from dataclasses import dataclass

import numpy as np

from dags.nodes import In, Node
from pipeline.retrieval import synthetic as S
from pipeline.stage import STAGES, Stage
from schemas.layouts import EMBED, PATHS, Schema


def _loose(s: Schema) -> Schema:
    """The real layout's arrays; meta optional (the synthetic generator writes only a few keys)."""
    return Schema(s.name, s.version, s.arrays, {k: f"{v} (optional)" for k, v in s.meta.items()} | {"backend": "(optional)"})


@dataclass(frozen=True)
class NoParams:
    pass


def _log(inputs):
    seed = zlib.crc32(inputs["raw"].path.read_bytes())
    return S.play_log(np.random.default_rng(seed), n_segments=6)


if "toy_paths" not in STAGES:
    STAGES.add(Stage("toy_paths", 1, NoParams, _loose(PATHS), lambda p, i: _log(i)[0]))
    STAGES.add(Stage("toy_embed", 1, NoParams, _loose(EMBED), lambda p, i: _log(i)[1]))

M = "tests.stages.retrieval_toys"
GRAPH = (
    Node("paths", "toy_paths", M, "log", (In("raw", "raw"),)),
    Node("embed", "toy_embed", M, "log", (In("raw", "raw"),)),
    Node("index_part", "index_part", "pipeline.stages.index", "play", (In("paths", "paths"), In("embed", "embed"))),
    Node("index", "index", "pipeline.stages.index", "dataset", (In("parts", "index_part", "play", load=False),)),
)
