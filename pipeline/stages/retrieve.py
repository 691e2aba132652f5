"""Stage ``retrieve``: one hand demo + the index -> the retrieved set (top K play windows).

Per hand sub-trajectory the method (``pipeline.retrieval.methods``) scores its candidates; the
best K per sub-trajectory are kept (``per_query``; else the best K over their union),
overlapping windows of one play segment removed (``select.py``), and weighted by
``weights.cost_weights`` per sub-trajectory.
Rows are sorted best first, so the first n rows are the top n. The methods read their settings
(``pipeline.retrieval.settings.RetrievalSettings``, built from these params) and, for the oracle,
the ground truth (``GroundTruth``), nothing else.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.errors import HandError
from pipeline.retrieval import weights as W
from pipeline.retrieval.index import open_index
from pipeline.retrieval.methods import METHODS, Demo
from pipeline.retrieval.select import select_top_k
from pipeline.retrieval.settings import GroundTruth, RetrievalSettings
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import RETRIEVED


@dataclass(frozen=True)
class RetrieveParams:
    method: str = "hand"  # hand | hand_no_vf | strap | random | oracle (graph variants set it)
    m: int = 100  # visually filtered play segments per hand sub-trajectory (authors' default)
    k: int = 25  # retrieved windows per demo: the paper's Table 1 counts the top 25 (authors' code: 20)
    normalize: bool = False  # divide S-DTW costs by the query length (mean cost per step)
    seed: int = 0  # random baseline only
    # Speed normalisation (pipeline/retrieval/resample.py): paths re-traced every resample_step
    # (image units) before S-DTW; 0 = the paper's raw relative steps. 0.02 measured better in the sim.
    # The index stores paths resampled at [stages.index_part] resample_step: keep the two equal, or
    # each query resamples its candidates itself (same result, about twice the latency at 1M).
    resample_step: float = 0.02
    # Multi-step demos (e.g. cook): K windows for each sub-trajectory, weights min-max scaled per
    # sub-trajectory, so every subtask gets its windows (S-DTW costs of different sub-trajectories
    # are not on one scale: the best K over their union can all match one subtask).
    # False = the best K over the union. A one-step demo retrieves K either way.
    per_query: bool = True
    first_weight: float = 1.0  # weight of C_visual's first-frame term (1 = the paper; 0 = last frame only)
    # weight of C_visual's contact-frame term: each side's frame of its lowest image point, where a
    # reach or press touches its object (retrieval/visual.py; 0 = the paper, no such term)
    contact_weight: float = 0.0
    # weight of the touched-colour term: ||touched(hand) - touched(play)||^2 from the touch stage (the
    # colours at the point each sub-trajectory went to, read before it got there; 0 = the paper)
    touch_weight: float = 0.0
    # methods.tip_gates: its k-th smallest tip distance to the play segments, over the largest possible,
    # is at most tip_gate. A hand that touches a part the gripper never touches keeps the wide window only
    tip_gate: float = 0.0  # the touched colours' tip part only where K play tips share its colour (0 = off)
    # weight of the moved term: (moved(hand) - moved(play))^2, the touch stage's first-to-last-frame colour
    # change at the touch point. A pick takes its block away, a tap leaves it: same 2D path (0 = the paper)
    moved_weight: float = 0.0
    rerank: float = 0.0  # > 0: final cost = S-DTW/mean + rerank * C_visual/mean (0 = the paper: filter only)
    # How rerank joins the two costs (retrieval/settings.py FUSIONS): "sum" as above, or "product":
    # S-DTW/mean x (C_visual/mean)^rerank, which lets whichever cost separates a query's candidates rank them
    fusion: str = "sum"
    # weight of the tail's S-DTW cost: the query from tail_lead resampled steps before its contact point (its
    # lowest image point in the second half) to its end, matched alone; the path cost is then S-DTW/mean +
    # tail_weight x tail/mean. A hand demo starts at rest and a play segment wherever the last primitive left
    # the arm, so the approach is the part of the query that says least (0 = the paper: the whole query only)
    tail_weight: float = 0.0
    tail_lead: int = 2
    # View warps (pipeline/retrieval/warps.py): each query is also matched as copies warped by
    # A = R(rot) @ [[x_scale, 0], [shear, y_scale]] over every combination; per play segment the best
    # cost x (1 + warp_penalty x strength(A)) counts. All empty = the identity only (the paper).
    warp_x_scale: tuple[float, ...] = ()
    warp_y_scale: tuple[float, ...] = ()
    warp_shear: tuple[float, ...] = ()  # vertical shear: y += shear * x
    warp_rot_deg: tuple[float, ...] = ()
    warp_penalty: float = 0.0
    # Visual-filter fallback (methods.filtered): a sub-trajectory whose top-M visual cost is within
    # this relative gap of the median cost skips the filter (0 = always filter, the paper).
    vf_min_gap: float = 0.0

    def __post_init__(self):
        check(self.method in METHODS, f"method must be one of {METHODS.names()}, got {self.method!r}")
        RetrievalSettings.of(self)  # checks what the methods read


def run(p: RetrieveParams, inputs) -> Artefact:
    index = open_index(inputs["index"], inputs["parts"])
    demo = Demo.of(inputs["paths"].require("paths"), inputs["embed"].require("embedding"), inputs.get("touch"))
    truth = GroundTruth(inputs.get("gt_play"), inputs.get("gt_hand"))
    cand = METHODS.get(p.method)(RetrievalSettings.of(p), demo, index, truth)
    queries = sorted({int(q) for q in cand.query})
    quotas = {q: p.k for q in queries} if p.per_query else None
    keep = select_top_k(cand.seg, cand.window, cand.cost, cand.query, p.k * len(quotas) if quotas else p.k, quotas)
    if len(keep) == 0:
        raise HandError(f"retrieve ({p.method}): no play window matched any of the demo's {len(demo.rel)} "
                        f"sub-trajectories (index: {index.n_segments} segments). Fix: check that the demo's "
                        "paths are not empty (sub-trajectories of >= 2 frames) and that play logs are indexed")
    seg = cand.seg[keep]
    cost = cand.cost[keep].astype(np.float64)
    arrays = {
        "log_index": index.log_index[seg].astype(np.int32),  # (K,)
        "window": cand.window[keep].astype(np.int64),  # (K, 2) frames [start, end)
        "cost": cost,  # (K,)
        "weight": _weights(cost, cand.query[keep], p.per_query),  # (K,) in [0.01, 100]; K = k x sub-trajectories
        "query": cand.query[keep].astype(np.int32),  # (K,)
        "query_window": demo.windows.astype(np.int64),  # (Q, 2)
        "segment": seg.astype(np.int64),  # (K,)
    }
    meta = {
        "log_ids": index.log_ids, "method": p.method, "k": p.k, "m": p.m,
        "task": _task(inputs),
        "weights": "exp(-C/mean C), min-max into [0.01, 100], over the K retrieved windows "
                   + ("of each query" if p.per_query else "of all queries"),
        "n_candidates": int(cand.n_scored if cand.n_scored >= 0 else len(cand.cost)),
    }
    return RETRIEVED.artefact(arrays, meta)


def _weights(cost: np.ndarray, query: np.ndarray, per_query: bool) -> np.ndarray:
    """(K,) costs -> (K,) weights: one scale over all K, or one per query (sub-trajectory)."""
    if not per_query:
        return W.cost_weights(cost)
    w = np.empty_like(cost)
    for q in np.unique(query):
        w[query == q] = W.cost_weights(cost[query == q])
    return w


def _task(inputs) -> str | None:
    """The demo's task name if an upstream artefact carries it (hand-demo metadata), else None."""
    for name in ("paths", "segment", "embed"):
        art = inputs.get(name)
        if art is not None and art.meta.get("task"):
            return str(art.meta["task"])
    return None


STAGE = STAGES.add(Stage("retrieve", 3, RetrieveParams, RETRIEVED, run,
                         doc="visual filter + S-DTW on hand paths -> top-K weighted play windows"))
