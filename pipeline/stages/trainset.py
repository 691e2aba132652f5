"""trainset: the windows a fine-tune trains on -- (play log id, [start, end), weight) -- and nothing else.

A ``retrieved`` artefact also carries the index's whole log list, segment numbers and candidate
counts, which change whenever a play log is added. This stage keeps only what training reads, in a
canonical order (by log id, then window), with ``log_ids`` listing only the logs the windows come
from. So a new play log from which no window is retrieved gives byte-identical output, and the
fine-tune (keyed by this output and by those logs' episodes, ``dags/graph.py``) stays cached.
``span`` and ``top`` (off by default; the affordances world sets them) choose which frames of the
retrieved windows train: the matched ones or the whole play sub-trajectories, all or the best few.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import RETRIEVED, TRAINSET


@dataclass(frozen=True)
class TrainsetParams:
    # "match": each window as S-DTW matched it to the hand's sub-trajectory; "segment": stretched to the
    # whole play sub-trajectory (the segment stage's bounds) that holds its middle frame, so a match that
    # ends before the push or the lift is done trains on the whole behaviour (the affordances world,
    # dev seeds: experiments/affordances_adapter.py, docs/findings/affordances.md)
    span: Literal["match", "segment"] = "match"
    top: int = 0  # keep only the this many best-weighted windows (0 = all of them)

    def __post_init__(self):
        check(self.span in ("match", "segment"), f"span must be 'match' or 'segment', got {self.span!r}")
        check(self.top >= 0, f"top must be >= 0 (0 = every retrieved window), got {self.top}")


def run(p: TrainsetParams, inputs) -> Artefact:
    ret = inputs["retrieved"]
    if p.top:
        ret = best_windows(ret.require(RETRIEVED.name), p.top)
    if p.span == "segment":
        segments = inputs.get("segments")
        if not segments:
            raise StageError("trainset: span = \"segment\" stretches windows to the play logs' sub-trajectories, "
                             "and this node has no `segments` input. Fix: set the span in the config's "
                             "[stages.trainset] (the graph then wires the play logs' segments in: pipeline/runner.py "
                             "graph_of), or set span = \"match\"")
        ret = whole_segments(ret.require(RETRIEVED.name), segments)
    return as_trainset(ret)


def best_windows(ret: Artefact, n: int) -> Artefact:
    """The ``n`` best-weighted windows of a retrieved set (ties: retrieval order)."""
    k = len(ret.arrays["weight"])
    keep = np.sort(np.argsort(-np.asarray(ret.arrays["weight"], np.float64), kind="stable")[:n])
    per_window = ("log_index", "window", "cost", "weight", "query", "segment")
    return Artefact(ret.schema, ret.version, {name: (v[keep] if name in per_window and len(v) == k else v)
                                              for name, v in ret.arrays.items()}, ret.meta)


def whole_segments(ret: Artefact, segments: dict[str, Artefact]) -> Artefact:
    """Each window stretched to cover the play sub-trajectory ([start, end) of its log's segment stage
    bounds) that holds its middle frame; its own frames stay covered."""
    win = np.asarray(ret.arrays["window"], np.int64).reshape(-1, 2).copy()
    for j, li in enumerate(np.asarray(ret.arrays["log_index"], np.int64)):
        lid = ret.meta["log_ids"][int(li)]
        if lid not in segments:
            raise StageError(f"trainset: play log {lid[:12]} has no segment artefact. Fix: `hand run segment`")
        b = np.asarray(segments[lid].require("segment").arrays["bounds"], np.int64).reshape(-1, 2)
        mid = (win[j, 0] + win[j, 1]) // 2
        s = int(np.clip(np.searchsorted(b[:, 0], mid, side="right") - 1, 0, len(b) - 1))
        win[j] = [min(win[j, 0], b[s, 0]), max(win[j, 1], b[s, 1])]
    return Artefact(ret.schema, ret.version, {**ret.arrays, "window": win}, ret.meta)


def as_trainset(art: Artefact) -> Artefact:
    """A trainset as is; a retrieved set reduced to its trainset (what finetune reads either way)."""
    if art.schema == TRAINSET.name:
        return art.require(TRAINSET.name, TRAINSET.version)
    ret = art.require(RETRIEVED.name)
    all_ids = ret.meta["log_ids"]
    li = ret.arrays["log_index"].astype(np.int64)  # (K,) index into all_ids
    win = ret.arrays["window"].astype(np.int64).reshape(-1, 2)  # (K, 2) [start, end) frames
    bad = np.flatnonzero((li < 0) | (li >= len(all_ids)) | (win[:, 0] < 0) | (win[:, 1] <= win[:, 0]))
    if len(bad):
        j = int(bad[0])
        raise StageError(f"trainset: retrieved window {j} is malformed (log_index {int(li[j])} of "
                         f"{len(all_ids)} logs, window {win[j].tolist()}; windows are [start, end), start < end). "
                         f"Fix: re-run the retrieve stage that produced it (`hand run retrieve`)")
    lids = [all_ids[int(i)] for i in li]  # (K,) play log id of each window
    weight = ret.arrays["weight"].astype(np.float64)  # (K,)
    order = sorted(range(len(lids)), key=lambda j: (lids[j], int(win[j, 0]), int(win[j, 1]), float(weight[j])))
    used = sorted(set(lids))
    pos = {lid: i for i, lid in enumerate(used)}
    return TRAINSET.artefact({
        "log_index": np.array([pos[lids[j]] for j in order], np.int32),
        "window": win[order].reshape(-1, 2),
        "weight": weight[order],
    }, {"log_ids": used, "task": ret.meta.get("task"), "method": ret.meta.get("method")})


STAGE = STAGES.add(Stage("trainset", 1, TrainsetParams, TRAINSET, run,
                         doc="the retrieved windows a fine-tune trains on, by play log id (canonical order)"))
