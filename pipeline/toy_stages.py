"""Tiny stages and a two-node graph for runner/executor tests and bench/bench_dask.py (no robot data).

Each run appends a line to $HAND_TOY_COUNTER (a spy).

With $HAND_TOY_GATE set, ``toy_read`` waits until that file exists before it returns, so a test
can act while tasks are certainly mid-run (kill a worker) and then let them finish."""
from __future__ import annotations

import os
import time
from dataclasses import dataclass

import numpy as np

from dags.nodes import In, Node
from pipeline.config import check
from pipeline.errors import LogError, StageError
from pipeline.stage import STAGES, Stage, TaskContext
from schemas.artefact import Artefact
from schemas.layouts import Schema

# Toy layouts (not registered in SCHEMAS): the runner validates toy outputs against these.
TOY = Schema("toy", 1, {"bytes": "uint8 (N,) the raw file's bytes x scale"}, {"n": "N"})
TOY_TOTAL = Schema("toy_total", 1, {"total": "int64 (1,) sum of every part's bytes"}, {"logs": "log ids summed"})


GATE_LIMIT_S = 300.0  # only turns a hang into a failure; far above what a loaded 2-core machine needs


def _await(path: str, limit_s: float, why: str) -> None:
    """Poll until ``path`` exists; LogError naming it after ``limit_s``."""
    end = time.monotonic() + limit_s
    while not os.path.exists(path):
        if time.monotonic() > end:
            raise LogError(path, f"{why} within {limit_s:.0f} s", fix="run them side by side")
        time.sleep(0.02)


def _count(name: str) -> None:
    path = os.environ.get("HAND_TOY_COUNTER")
    if path:
        with open(path, "a") as f:
            f.write(name + "\n")


@dataclass(frozen=True)
class ReadParams:
    scale: int = 1
    sleep_s: float = 0.0

    def __post_init__(self):
        check(self.scale > 0, f"scale must be > 0, got {self.scale}")


def _read(p: ReadParams, inputs) -> Artefact:
    _count("toy_read")
    raw = inputs["raw"]
    data = raw.path.read_bytes()
    if data.startswith(b"CRASH"):  # a native crash or an OOM kill of the worker
        os._exit(3)
    if data.startswith(b"BAD"):
        raise LogError(str(raw.path), "file starts with BAD", expected="anything else", fix="remove it")
    if data.startswith(b"SAME"):  # one error, word for word, for every such log (a setting, not a log, is wrong)
        raise StageError("toy_read: SAME logs all fail alike. Fix: set what the message says")
    gate = os.environ.get("HAND_TOY_GATE")
    if gate:
        _await(gate, GATE_LIMIT_S, "the test did not create it")
    time.sleep(p.sleep_s)
    return Artefact("toy", 1, {"bytes": np.frombuffer(data, np.uint8) * p.scale}, {"n": len(data)})


@dataclass(frozen=True)
class NoParams:
    pass


def _sum(p: NoParams, inputs) -> Artefact:
    _count("toy_sum")
    total = sum(int(a.arrays["bytes"].sum()) for a in inputs["parts"].values())
    return Artefact("toy_total", 1, {"total": np.array([total], np.int64)}, {"logs": sorted(inputs["parts"])})


@dataclass(frozen=True)
class TagParams:
    tag: str = "tag"  # what the run appends to the counter
    mark: bool = False  # True: also create the file $HAND_TOY_MARK names
    await_mark_s: float = 0.0  # > 0: first wait up to this long for that file (then fail)


def _tag(p: TagParams, inputs) -> Artefact:
    mark = os.environ["HAND_TOY_MARK"] if (p.mark or p.await_mark_s) else ""
    if p.await_mark_s:
        _await(mark, p.await_mark_s, "no task created it while this one waited")
    _count(p.tag)
    if p.mark:
        open(mark, "w").close()
    return Artefact("toy", 1, {"bytes": np.zeros(1, np.uint8)}, {"n": 1})


def _ctx(p: NoParams, inputs, ctx: TaskContext) -> Artefact:
    _count(f"progress={ctx.progress}")  # what the task's context said
    return Artefact("toy", 1, {"bytes": np.frombuffer(inputs["raw"].path.read_bytes(), np.uint8)}, {"n": 1})


if "toy_read" not in STAGES:
    STAGES.add(Stage("toy_read", 1, ReadParams, TOY, _read))
    STAGES.add(Stage("toy_sum", 1, NoParams, TOY_TOTAL, _sum))
    STAGES.add(Stage("toy_tag", 1, TagParams, TOY, _tag))
    STAGES.add(Stage("toy_ctx", 1, NoParams, TOY, _ctx, takes_context=True))

M = "pipeline.toy_stages"
GRAPH = (
    Node("read", "toy_read", M, "log", (In("raw", "raw"),)),
    Node("total", "toy_sum", M, "dataset", (In("parts", "read", "play"),)),
)
