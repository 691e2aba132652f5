"""Toy stages for the distributed tests: one asks for a GPU worker, one crashes its worker."""
from __future__ import annotations

import os
from dataclasses import dataclass

import numpy as np

from dags.nodes import In, Node
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import Schema
from pipeline import toy_stages


@dataclass(frozen=True)
class GpuParams:
    gain: int = 2


def _double(p: GpuParams, inputs) -> Artefact:
    return Artefact("toy", 1, {"bytes": inputs["read"].arrays["bytes"] * p.gain}, {})


@dataclass(frozen=True)
class NoParams:
    pass


def _crash(p: NoParams, inputs) -> Artefact:
    """With $HAND_CRASH_MARKS (a folder) and $HAND_CRASH_AFTER (n), each good log leaves a mark and
    the crash waits for n marks first: a good task assigned to a worker when it dies is counted as
    suspect by Dask, and by chance of scheduling could be killed along with the culprit."""
    data = inputs["raw"].path.read_bytes()
    marks = os.environ.get("HAND_CRASH_MARKS")
    if data.startswith(b"CRASH"):
        if marks:
            from tests.waits import wait_for

            n = int(os.environ["HAND_CRASH_AFTER"])
            try:  # short: a good task queued behind this one on the same worker must not stall the test
                wait_for(lambda: len(os.listdir(marks)) >= n, "the good logs", limit_s=20)
            except AssertionError:
                pass
        os._exit(3)  # the worker process dies mid-task, as on a segfault or the OOM killer
    if marks:
        open(os.path.join(marks, inputs["raw"].path.name), "w").close()
    return Artefact("toy", 1, {"bytes": np.frombuffer(data, np.uint8)}, {})


BYTES = Schema("toy", 1, {"bytes": "uint8 (N,) bytes"}, {})  # toy layout, validated by the runner

if "toy_gpu" not in STAGES:
    # resources as a function of the params, as a stage with one model backend among CPU ones would
    STAGES.add(Stage("toy_gpu", 1, GpuParams, BYTES, _double, resources=lambda p: {"GPU": 1} if p["gain"] > 1 else {}))
    STAGES.add(Stage("toy_crash", 1, NoParams, BYTES, _crash))

GRAPH = (
    toy_stages.GRAPH[0],
    Node("double", "toy_gpu", __name__, "log", (In("read", "read"),)),
    toy_stages.GRAPH[1],
)
CRASH_GRAPH = (Node("crash", "toy_crash", __name__, "log", (In("raw", "raw"),)),)
