"""Retrieval methods, by name: each turns one hand demo + the index into ranked candidates.

- ``hand``: visual filter (top M per hand sub-trajectory; ``vf_min_gap``: every segment when
  the filter is unsure), then S-DTW on relative 2D paths (resampled at uniform arc length first
  when ``resample_step > 0``, the default; see resample.py), optionally of several view-warped
  copies of each query (warps.py; the best per segment, priced by the warp's strength) and
  re-ranked by the visual cost (``rerank``).
- ``hand_no_vf``: S-DTW on paths over every play segment (HAND without the visual filter).
- ``strap``: S-DTW over per-frame image embeddings, no paths (STRAP), matmul local cost.
- ``random``: uniformly drawn play segments (seeded by the demo's content).
- ``oracle``: play segments whose ground-truth label is the query's; for scale only.

A candidate is one (hand sub-trajectory, play segment) pair with its best window in frames.
``select.select_top_k`` then keeps the best K per sub-trajectory (or over their union).
"""
from __future__ import annotations

import zlib
from dataclasses import dataclass
from typing import Callable

import numpy as np

from pipeline.embedding.objects import merge_brightness
from pipeline.embedding.touch import split
from pipeline.errors import HandError
from pipeline.registry import Registry
from pipeline.retrieval import labels as L
from pipeline.retrieval.index import IndexView, _emb, moved_of, paths_arrays, touched_of
from pipeline.retrieval.resample import resample
from pipeline.retrieval.sdtw import align_cost, align_ranges, local_cost_matrix, starts_for
from pipeline.retrieval.settings import GroundTruth, RetrievalSettings
from pipeline.retrieval.visual import CONTACT_SKIP, contact_frames, sq_dists, top_m, visual_costs
from pipeline.retrieval.warps import apply, strength, warp_family
from schemas.artefact import Artefact


@dataclass
class Demo:
    """The hand demo's sub-trajectories (queries)."""

    rel: list[np.ndarray]  # per query (n_q, 2) relative path
    windows: np.ndarray  # (Q, 2) frames [start, end) in the hand log
    emb: np.ndarray  # (T, D) per-frame embeddings of the hand log
    contact: np.ndarray | None = None  # (Q,) each query's contact frame (visual.contact_frames)
    touched: np.ndarray | None = None  # (Q, D2) the touch stage's histograms, if given
    tip_weight: float = 0.0  # the touch stage's tip_weight: its tip part's squared norm for a full colour
    moved: np.ndarray | None = None  # (Q,) the touch stage's first-to-last-frame colour change, if given

    @classmethod
    def of(cls, paths: Artefact, embed: Artefact, touch: Artefact | None = None) -> "Demo":
        rel, off, bounds = paths_arrays(paths, "hand demo")
        emb = _emb(embed, int(bounds[:, 1].max()) if len(bounds) else 0, "hand demo")
        return cls([rel[off[s] : off[s + 1]] for s in range(len(bounds))], bounds, emb,
                   contact_frames(rel, off, bounds[:, 0]),
                   None if touch is None else touched_of(touch, len(bounds), "hand demo"),
                   0.0 if touch is None else float(touch.meta.get("tip_weight", 0.0)),
                   None if touch is None else moved_of(touch, len(bounds), "hand demo"))


@dataclass
class Candidates:
    seg: np.ndarray  # (n,) play segment index in the index
    window: np.ndarray  # (n, 2) frames [start, end) in that segment's log
    cost: np.ndarray  # (n,) lower is better
    query: np.ndarray  # (n,) hand sub-trajectory index
    n_scored: int = -1  # (query, segment) pairs scored before the best were kept; -1 = all of them

    @classmethod
    def concat(cls, parts: list["Candidates"]) -> "Candidates":
        if not parts:
            return cls(np.zeros(0, np.int64), np.zeros((0, 2), np.int64), np.zeros(0), np.zeros(0, np.int64))
        return cls(*(np.concatenate([getattr(p, f) for p in parts]) for f in ("seg", "window", "cost", "query")))


Method = Callable[[RetrievalSettings, Demo, IndexView, GroundTruth], Candidates]
METHODS: Registry[Method] = Registry("retrieval method")


def _align_all(queries: list[np.ndarray], data: np.ndarray, lo_hi: list[tuple[np.ndarray, np.ndarray]],
               segs: list[np.ndarray], normalize: bool, k: int, path_steps: bool, index: IndexView,
               local_cost: str, scored: list[tuple[np.ndarray, np.ndarray]] | None = None,
               frame_of: np.ndarray | None = None) -> Candidates:
    """S-DTW of each query against its candidate rows; starts for each query's best Q*k only.

    Q*k is enough: each segment yields at most Q candidates, so the best Q*k hold >= k segments
    and overlap removal still leaves K windows (per query, or over the union). ``scored``: (cost, end) per query if computed already.
    ``frame_of``: for resampled paths (``resample.py``), the original step of every row of ``data``.
    """
    cost_q, end_q = [], []
    for n, (q, (lo, hi)) in enumerate(zip(queries, lo_hi)):
        c, e = scored[n] if scored is not None else align_ranges(q, data, lo, hi, local_cost=local_cost)
        cost_q.append(c / len(q) if normalize else c)
        end_q.append(e)
    allc = np.concatenate(cost_q) if cost_q else np.zeros(0)
    n_q = len(queries)
    qid = np.concatenate([np.full(len(c), i) for i, c in enumerate(cost_q)]) if cost_q else np.zeros(0, np.int64)
    # each query's own best Q*k: retrieval may keep k per query, whatever the other queries cost
    best = np.concatenate([np.flatnonzero(qid == i)[np.argsort(cost_q[i], kind="stable")[: max(n_q, 1) * k]]
                           for i in range(n_q)]) if n_q else np.zeros(0, np.int64)
    pos = np.concatenate([np.arange(len(c)) for c in cost_q]) if cost_q else np.zeros(0, np.int64)
    out = []
    for i in range(n_q):
        mine = best[qid[best] == i]
        if len(mine) == 0:
            continue
        p = pos[mine]
        lo, _ = lo_hi[i]
        st = starts_for(queries[i], data, lo, end_q[i], p, local_cost)[p]
        en = end_q[i][p]
        s = segs[i][p]
        fs, fe = index.bounds[s, 0], index.bounds[s, 1]
        if frame_of is not None:  # resampled steps [st, en) -> original steps
            lo_p = lo[p]
            st, en = frame_of[lo_p + st, 0], frame_of[lo_p + en - 1, 1]
        if path_steps:  # steps [st, en) move between frames st .. en (inclusive)
            win = np.stack([fs + st, np.minimum(fs + en + 1, fe)], 1)
        else:  # one row per frame
            win = np.stack([fs + st, fs + en], 1)
        out.append(Candidates(s.astype(np.int64), win.astype(np.int64), cost_q[i][p], np.full(len(p), i, np.int64)))
    res = Candidates.concat(out)
    res.n_scored = int(len(allc))
    return res


def _live_queries(demo: Demo) -> list[int]:
    return [i for i, r in enumerate(demo.rel) if len(r) > 0]


def _path_method(p: RetrievalSettings, demo: Demo, index: IndexView, visual: bool) -> Candidates:
    live = _live_queries(demo)
    if not live:
        return Candidates.concat([])
    segs, vcs = [], []
    if visual:
        win = demo.windows[live]  # (Q, 2)
        allvc = visual_costs(demo.emb[win[:, 0]], demo.emb[win[:, 1] - 1], index.emb_first, index.emb_last,
                             p.first_weight, extra_terms(p, demo, index, live))  # (Q, S)
        vcs = list(allvc)
        segs = [filtered(vc, p.m, p.vf_min_gap) for vc in vcs]
    else:
        segs = [np.arange(index.n_segments) for _ in live]
    # view warps (warps.py): every query in W warped copies, scored as extra queries, owner = live query
    A = warp_family(p.warp_x_scale, p.warp_y_scale, p.warp_shear, p.warp_rot_deg)  # (W, 2, 2), identity first
    pen = 1.0 + p.warp_penalty * strength(A)  # (W,)
    owner = np.repeat(np.arange(len(live)), len(A))  # (Q W,)
    wid = np.tile(np.arange(len(A)), len(live))
    queries = [apply(demo.rel[live[o]], A[w]) for o, w in zip(owner, wid)]
    segs = [segs[o] for o in owner]
    rel, lo_all, hi_all, frame_of = index.rel_xy, index.path_offsets[:-1], index.path_offsets[1:], None
    if p.resample_step > 0:  # speed normalisation (resample.py)
        if index.resample_step == p.resample_step:  # the parts hold every path resampled at this step
            rel, lo_all, hi_all, frame_of = index.rs_xy, index.rs_offsets[:-1], index.rs_offsets[1:], index.rs_frame_of
        else:  # resample now, only the segments still in play
            used = np.unique(np.concatenate(segs)) if segs else np.zeros(0, np.int64)
            rel, lo_u, hi_u, frame_of = resample(rel, lo_all[used], hi_all[used], p.resample_step)
            lo_all, hi_all = np.zeros(index.n_segments, np.int64), np.zeros(index.n_segments, np.int64)
            lo_all[used], hi_all[used] = lo_u, hi_u
        queries = [resample(q, [0], [len(q)], p.resample_step)[0] for q in queries]
    lo_hi = [(lo_all[s], hi_all[s]) for s in segs]
    scored = [align_ranges(q, rel, lo, hi, local_cost="direct") for q, (lo, hi) in zip(queries, lo_hi)]
    costs = [(c / len(q) if p.normalize else c) * pen[w] for (c, _), q, w in zip(scored, queries, wid)]  # a warp pays
    if p.tail_weight > 0:
        tails = [align_ranges(query_tail(q, p.tail_lead), rel, lo, hi, local_cost="direct")[0] * pen[w]
                 for q, (lo, hi), w in zip(queries, lo_hi, wid)]
        costs = _with_tails(costs, tails, owner, p.tail_weight)
    if visual and p.rerank > 0:
        costs = _rerank(costs, owner, vcs, segs, p.rerank, p.fusion)
    # final costs in hand: only each query's best Q*k are backtracked for their starts
    c = _align_all(queries, rel, lo_hi, segs, False, p.k, True, index, "direct",
                   [(cc, e) for cc, (_, e) in zip(costs, scored)], frame_of=frame_of)
    if len(c.cost):
        c.query = owner[c.query]  # warped copies -> their live query
    c.query = np.asarray(live, np.int64)[c.query] if len(c.query) else c.query
    return c


def extra_terms(p: RetrievalSettings, demo: Demo, index: IndexView, live: list[int]) -> list[tuple[float, np.ndarray, np.ndarray]]:
    """C_visual's terms beyond the first and last frames: (weight, live queries' (Q, D'), segments'
    (S, D')) for the contact frames (``contact_weight``), the touched colours (``touch_weight``) and
    whether the touched object stayed where it was (``moved_weight``)."""
    terms = []
    if p.contact_weight:
        terms.append((p.contact_weight, *contact_embeddings(demo, index, live)))
    if p.touch_weight:
        hq, hs = touched_embeddings(demo, index, live)
        if p.tip_gate > 0 and demo.tip_weight > 0:  # the wide part for all, the tip part where it is found
            (wq, tq), (ws, ts, ts_merged) = split(hq), index.touched_tips
            gate = tip_gates(tq, ts_merged, demo.tip_weight, p.k, p.tip_gate)
            terms.append((p.touch_weight, wq, ws))
            terms.append((p.touch_weight * gate[:, None], tq, ts))
        else:
            terms.append((p.touch_weight, hq, hs))
    if p.moved_weight:
        mq, ms = moved_values(demo, index, live)
        terms.append((p.moved_weight, mq[:, None], ms[:, None]))
    return terms


def moved_values(demo: Demo, index: IndexView, live: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(Q,) the live queries' and (S,) the segments' first-to-last-frame colour change (stage ``touch``)."""
    if demo.moved is None or index.moved is None:
        side = "the demo" if demo.moved is None else "the index parts"
        raise HandError(f"moved_weight > 0 needs the touch stage's `moved` (touch v6), and {side} has none. "
                        "Fix: `hand run touch index_part index` (touch feeds index_part and retrieve), or set "
                        "[stages.retrieve] moved_weight = 0")
    return demo.moved[live], index.moved


def tip_gates(tip_q: np.ndarray, merged_s: np.ndarray, tip_weight: float, k: int, gate: float) -> np.ndarray:
    """(Q, D) queries' tip parts (stage touch: sqrt(tip_weight) x a histogram) and (S, N_HUE + 1) the
    segments' brightness-merged ones (``IndexView.touched_tips``) -> (Q,) 1.0 where a query's tip
    colour is found in the play data, else 0.0.

    Found: the k-th smallest squared distance between brightness-merged tip histograms (a hue's two
    brightness levels as one: a new scene's light moves an object across the split), over 2 x
    tip_weight (two different full colours), is at most ``gate``. Where no K play segments share
    the query's tip colour, the tip term only adds noise of up to its full weight, and neighbouring
    objects' windows come in (docs/findings/retrieval.md, experiments/diag_tip_gate.py)."""
    if not len(merged_s):
        return np.ones(len(tip_q))
    d = sq_dists(merge_brightness(tip_q), merged_s)  # (Q, S)
    kk = min(k, d.shape[1]) - 1
    kth = np.partition(d, kk, axis=1)[:, kk]
    return (kth / (2.0 * tip_weight) <= gate).astype(np.float64)


def contact_embeddings(demo: Demo, index: IndexView, live: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(Q, D) the live queries' and (S, D) the segments' contact-frame embeddings."""
    if index.emb_contact is None:
        raise HandError("contact_weight > 0 needs contact-frame embeddings in the index, and its parts "
                        "predate them (index_part v2). Fix: re-run `hand run index_part index`, or set "
                        "[stages.retrieve] contact_weight = 0")
    if demo.contact is None:
        raise HandError("contact_weight > 0 needs the demo's contact frames. Fix: build the Demo with Demo.of")
    return demo.emb[demo.contact[live]], index.emb_contact


def touched_embeddings(demo: Demo, index: IndexView, live: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """(Q, D2) the live queries' and (S, D2) the segments' touched colours (stage ``touch``)."""
    if demo.touched is None or index.touched is None:
        side = "the demo" if demo.touched is None else "the index parts"
        raise HandError(f"touch_weight > 0 needs the touch stage's histograms, and {side} has none. Fix: "
                        "wire `touch` into index_part and retrieve (dags/graph.py does) and re-run "
                        "`hand run touch index_part index`, or set [stages.retrieve] touch_weight = 0")
    if demo.touched.shape[1] != index.touched.shape[1]:
        raise HandError(f"touched colours are {demo.touched.shape[1]}-d for the demo and {index.touched.shape[1]}-d "
                        "in the index. Fix: run touch with the same settings on hand and play logs")
    return demo.touched[live], index.touched


def filtered(vc: np.ndarray, m: int, min_gap: float) -> np.ndarray:
    """The visual filter's top ``m`` segments, or every segment when the filter is unsure.

    Unsure: the top m's mean cost is within ``min_gap`` (relative) of the median cost, i.e. the
    filter barely separates them from the rest -- what a new scene does to an embedding tuned on
    the old one. ``min_gap = 0`` always filters (the paper).
    """
    top = top_m(vc, m)
    if min_gap > 0 and len(top) < len(vc):
        med = float(np.median(vc))
        if med <= 0 or (med - float(np.mean(vc[top]))) / med < min_gap:
            return np.arange(len(vc))
    return top


def query_tail(q: np.ndarray, lead: int) -> np.ndarray:
    """(n, 2) resampled relative steps -> the steps from ``lead`` before its contact point (its lowest
    image point after the first CONTACT_SKIP of its steps, as visual.contact_frames) to its end."""
    if len(q) == 0:
        return q
    y = np.cumsum(q[:, 1], dtype=np.float64)  # (n,) image y after each step; y grows down the image
    k = int(len(q) * CONTACT_SKIP)
    contact = k + int(np.argmax(y[k:]))
    return q[max(contact - lead, 0):]


def _mean_of(parts: list[np.ndarray]) -> float:
    return max(float(np.mean(np.concatenate(parts))), 1e-12)


def _with_tails(costs: list[np.ndarray], tails: list[np.ndarray], owner: np.ndarray, w: float) -> list[np.ndarray]:
    """Path cost = S-DTW / its mean + w * the tail's S-DTW / its mean, per live query (means over the
    query's candidates: every warp, every filtered segment), so the two are on one scale."""
    out = list(costs)
    for o in np.unique(owner):
        mine = np.flatnonzero(owner == o)
        full_mean, tail_mean = _mean_of([costs[j] for j in mine]), _mean_of([tails[j] for j in mine])
        for j in mine:
            out[j] = costs[j] / full_mean + w * tails[j] / tail_mean
    return out


def _rerank(costs: list[np.ndarray], owner: np.ndarray, vcs: list[np.ndarray], segs: list[np.ndarray],
            lam: float, fusion: str = "sum") -> list[np.ndarray]:
    """Final cost, per live query: ``sum`` = S-DTW cost / its mean + lam * C_visual / its mean;
    ``product`` = S-DTW cost / its mean x (C_visual / its mean)^lam.

    ``costs[j]`` scores ``segs[j]`` for warped copy j of live query ``owner[j]``; both means are
    over that query's candidates (every warp, every filtered segment), so both terms are
    scale-free: the visual similarity then also ranks among the segments that pass the filter,
    instead of only gating them. The sum lets the cost with the wider spread decide; the product
    compares ratios, so a visual cost 5x below the rest counts as much as an S-DTW cost 5x below.
    """
    out = list(costs)
    for o in np.unique(owner):
        mine = np.flatnonzero(owner == o)
        dtw_mean = _mean_of([costs[j] for j in mine])
        vis_mean = _mean_of([vcs[o][segs[j]] for j in mine])
        for j in mine:
            vis = vcs[o][segs[j]] / vis_mean
            if fusion == "product":
                out[j] = costs[j] / dtw_mean * np.maximum(vis, 1e-12) ** lam
            else:
                out[j] = costs[j] / dtw_mean + lam * vis
    return out


@METHODS.register("hand")
def hand(p: RetrievalSettings, demo: Demo, index: IndexView, truth: GroundTruth) -> Candidates:
    _same_width(demo, index)
    return _path_method(p, demo, index, visual=True)


@METHODS.register("hand_no_vf")
def hand_no_vf(p: RetrievalSettings, demo: Demo, index: IndexView, truth: GroundTruth) -> Candidates:
    return _path_method(p, demo, index, visual=False)


def _same_width(demo: Demo, index: IndexView) -> None:
    if demo.emb.shape[1] != index.frame_emb.shape[1]:
        raise HandError(f"hand embeddings are {demo.emb.shape[1]}-d, play ones {index.frame_emb.shape[1]}-d. "
                        "Fix: embed hand and play logs with the same [stages.embed] backend")


@METHODS.register("strap")
def strap(p: RetrievalSettings, demo: Demo, index: IndexView, truth: GroundTruth) -> Candidates:
    _same_width(demo, index)
    segs = np.arange(index.n_segments)
    lo, hi = index.frame_rows(segs)
    queries = [demo.emb[a:b] for a, b in demo.windows]
    # one BLAS call for every query: (sum H_q, F) clamped Euclidean distances
    C = local_cost_matrix(np.concatenate(queries), index.frame_emb, "matmul")
    cut = np.concatenate([[0], np.cumsum([len(q) for q in queries])])
    scored = [align_cost(C[cut[n] : cut[n + 1]], lo, hi) for n in range(len(queries))]
    return _align_all(queries, index.frame_emb, [(lo, hi)] * len(queries), [segs] * len(queries),
                      p.normalize, p.k, False, index, "matmul", scored)


@METHODS.register("random")
def random(p: RetrievalSettings, demo: Demo, index: IndexView, truth: GroundTruth) -> Candidates:
    digest = zlib.crc32(np.ascontiguousarray(demo.windows).tobytes() + demo.emb[:1].tobytes())
    rng = np.random.default_rng([p.seed, digest])
    n = min(p.k, index.n_segments)
    segs = rng.choice(index.n_segments, size=n, replace=False)
    q = rng.integers(0, max(len(demo.rel), 1), size=n)
    return Candidates(segs.astype(np.int64), index.bounds[segs].astype(np.int64), np.zeros(n), q.astype(np.int64))


@METHODS.register("oracle")
def oracle(p: RetrievalSettings, demo: Demo, index: IndexView, truth: GroundTruth) -> Candidates:
    gt_play, gt_hand = truth.play, truth.hand
    if not gt_play or gt_hand is None:
        raise HandError("the oracle needs ground truth (inputs gt_play and gt_hand). "
                        "Fix: use simulated logs with /sim/ topics, or drop retrieve.oracle")
    seg_label = segment_labels(index, gt_play)
    h_ids, h_labels = L.task_ids(gt_hand), list(gt_hand.meta.get("labels", []))
    fallback = L.demo_task(gt_hand)
    out = []
    for i in _live_queries(demo):
        a, b = demo.windows[i]
        target = L.window_label(h_ids, h_labels, int(a), int(b)) or fallback
        segs = np.flatnonzero(np.array([lab == target for lab in seg_label], bool))
        if len(segs) == 0:
            continue
        c, _ = align_ranges(demo.rel[i], index.rel_xy, index.path_offsets[segs], index.path_offsets[segs + 1])
        out.append(Candidates(segs, index.bounds[segs].astype(np.int64), c, np.full(len(segs), i, np.int64)))
    return Candidates.concat(out)


def segment_labels(index: IndexView, gt_play: dict[str, Artefact]) -> list[str | None]:
    """Ground-truth majority label of every play segment of the index (None if unknown)."""
    per_log = {}
    for lid, gt in gt_play.items():
        per_log[lid] = (L.task_ids(gt), list(gt.meta.get("labels", [])))
    out: list[str | None] = []
    for s in range(index.n_segments):
        got = per_log.get(index.log_ids[int(index.log_index[s])])
        out.append(None if got is None else L.window_label(got[0], got[1], *map(int, index.bounds[s])))
    return out
