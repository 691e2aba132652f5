"""trainset: the windows a fine-tune trains on -- (play log id, [start, end), weight) -- and nothing else.

A ``retrieved`` artefact also carries the index's whole log list, segment numbers and candidate
counts, which change whenever a play log is added. This stage keeps only what training reads, in a
canonical order (by log id, then window), with ``log_ids`` listing only the logs the windows come
from. So a new play log from which no window is retrieved gives byte-identical output, and the
fine-tune (keyed by this output and by those logs' episodes, ``dags/graph.py``) stays cached.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import RETRIEVED, TRAINSET


@dataclass(frozen=True)
class TrainsetParams:
    pass


def run(p: TrainsetParams, inputs) -> Artefact:
    return as_trainset(inputs["retrieved"])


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
