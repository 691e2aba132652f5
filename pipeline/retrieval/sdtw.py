"""Subsequence DTW of one query against many references, in one compiled call.

``cost, start, end = subsequence_dtw(query, references)`` aligns the whole query (H, d) to the
best contiguous window ``[start, end)`` of every reference (T_i, d): free start and free end in
the reference, Euclidean local cost, steps (1,0), (0,1), (1,1) -- so a reference shorter than
the query can still match (one reference step may absorb several query steps). The recurrence
is written out in ``_kernels.py``.

- ``normalize=False`` (default): the plain cumulative cost. ``normalize=True`` divides it by the
  query length H (mean cost per query step), which makes queries of different lengths comparable.
- ``local_cost="direct"`` computes ||q - r|| from differences (exact, no NaN on self-matches);
  ``"matmul"`` uses sqrt(max(|q|^2 - 2 q.r + |r|^2, 0)), one BLAS call, for wide features (STRAP,
  d = 384). The clamp is what keeps an exact self-match from giving NaN. ``"auto"`` picks direct
  for d <= 8.
- ``starts``: None backtracks every reference's start; an int k backtracks only the k lowest
  costs and leaves the others at -1 (retrieval only needs the top K).

Costs and ends come from a float32 DP; starts from a float64 re-run on the chosen references.
"""
from __future__ import annotations

from typing import Literal, Sequence

import numpy as np

from pipeline.errors import HandError
from pipeline.retrieval import _kernels as K


class AlignmentInputError(HandError, ValueError):
    """A query or reference has the wrong shape or holds NaN/inf."""


def _check(query: np.ndarray, refs: Sequence[np.ndarray]) -> tuple[np.ndarray, list[np.ndarray]]:
    q = np.asarray(query, np.float32)
    if q.ndim != 2 or q.shape[0] == 0:
        raise AlignmentInputError(f"query must be a non-empty (H, d) array, got shape {q.shape}")
    if not np.isfinite(q).all():
        raise AlignmentInputError("query holds NaN or inf values. Fix: fill lost track points before S-DTW")
    out = list(refs)
    d = q.shape[1]
    for n, r in enumerate(out):
        if not (isinstance(r, np.ndarray) and r.ndim == 2 and r.shape[1] == d):  # fast path: arrays already
            r = np.asarray(r, np.float32)
            if r.ndim != 2 or r.shape[1] != d:
                raise AlignmentInputError(f"reference #{n} must be (T, {d}) like the query, got shape {r.shape}")
            out[n] = r
    return q, out


def flatten(refs: list[np.ndarray], d: int) -> tuple[np.ndarray, np.ndarray]:
    """References (each (L_i, d)) -> packed data (sum L_i, d) float32 and offsets (n + 1,) int64 into it."""
    offsets = np.zeros(len(refs) + 1, np.int64)
    np.cumsum(np.fromiter((r.shape[0] for r in refs), np.int64, len(refs)), out=offsets[1:])
    data = np.concatenate(refs, axis=0, dtype=np.float32) if refs else np.zeros((0, d), np.float32)
    return data, offsets


def local_cost_matrix(q: np.ndarray, data: np.ndarray, method: str) -> np.ndarray:
    """(H, d), (n, d) -> (H, n) float32 Euclidean distances."""
    if method == "matmul":
        sq = np.einsum("ij,ij->i", q, q)[:, None] + np.einsum("ij,ij->i", data, data)[None, :] - 2.0 * (q @ data.T)
        return np.sqrt(np.maximum(sq, 0.0)).astype(np.float32)  # the clamp: no NaN on self-matches
    diff = q[:, None, :] - data[None, :, :]  # (H, n, d)
    return np.sqrt((diff * diff).sum(-1)).astype(np.float32)


class _Plan:
    """Lane groups for references [lo[r], hi[r]): sorted by length, ``K.LANES`` per group."""

    def __init__(self, lo: np.ndarray, hi: np.ndarray):
        self.lo = np.ascontiguousarray(lo, np.int64)
        self.hi = np.ascontiguousarray(hi, np.int64)
        self.lens = self.hi - self.lo
        order = np.argsort(-self.lens, kind="stable").astype(np.int64)
        self.order = order[self.lens[order] > 0]  # empty references are not scored
        n_groups = (len(self.order) + K.LANES - 1) // K.LANES
        self.slot_lens = np.zeros(n_groups * K.LANES, np.int64)
        self.goff = np.zeros(n_groups, np.int64)
        self.glen = np.zeros(n_groups, np.int64)
        self.c_slot = np.empty(n_groups * K.LANES, np.float32)
        self.e_slot = np.empty(n_groups * K.LANES, np.int64)
        if len(self.order):
            K.plan_groups(self.lo, self.hi, self.order, self.slot_lens, self.goff, self.glen)

    def results(self) -> tuple[np.ndarray, np.ndarray]:
        """(cost (N,) float64, inf for empty references; end (N,) exclusive, 0 for empty)."""
        cost = np.full(len(self.lo), np.inf, np.float64)
        end = np.zeros(len(self.lo), np.int64)
        cost[self.order] = self.c_slot[: len(self.order)]
        end[self.order] = self.e_slot[: len(self.order)]
        return cost, end

    def run_cost(self, C: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        P = K.pack_cost(C, lo, hi, self.order, self.goff, self.glen)  # (steps, H, LANES)
        K.sdtw_cost(P, self.goff, self.glen, self.slot_lens, self.c_slot, self.e_slot)


def align_ranges(
    query: np.ndarray,
    data: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    *,
    local_cost: Literal["auto", "direct", "matmul"] = "auto",
) -> tuple[np.ndarray, np.ndarray]:
    """Cost and exclusive end (relative to ``lo``) of every reference ``data[lo[r]:hi[r]]``.

    The fast path behind ``subsequence_dtw`` for callers that already hold packed rows (the
    index): no copy of the references is made in Python. Float32 DP; empty references get cost
    inf and end 0.
    """
    plan = _Plan(lo, hi)
    if len(plan.order) == 0:
        return plan.results()
    method = resolve_cost(local_cost, query.shape[1])
    q32 = np.ascontiguousarray(query, np.float32)
    if query.shape[1] == 2 and method == "direct":
        X = K.pack_lanes(data, plan.lo, plan.hi, plan.order, plan.goff, plan.glen)  # (steps, 2, LANES)
        K.sdtw_xy(q32, X, plan.goff, plan.glen, plan.slot_lens, plan.c_slot, plan.e_slot)
        return plan.results()
    # local costs only over the rows the references use, in row order (a view when contiguous)
    by_lo = plan.order[np.argsort(plan.lo[plan.order], kind="stable")]
    lens_u = plan.lens[by_lo]
    col0 = np.cumsum(lens_u) - lens_u  # first column of each reference in C
    rows = np.repeat(plan.lo[by_lo] - col0, lens_u) + np.arange(int(lens_u.sum()))
    sub = data[rows[0] : rows[-1] + 1] if np.all(np.diff(rows) == 1) else data[rows]
    C = local_cost_matrix(q32, np.ascontiguousarray(sub, np.float32), method)  # (H, rows)
    lo2 = np.zeros(len(plan.lo), np.int64)
    lo2[by_lo] = col0
    plan.run_cost(C, lo2, lo2 + plan.lens)
    return plan.results()


def align_cost(C: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Like ``align_ranges`` from a precomputed local-cost matrix C (H, n): reference r is columns
    [lo[r], hi[r]). Lets one BLAS call serve several queries (STRAP stacks them)."""
    plan = _Plan(lo, hi)
    if len(plan.order):
        plan.run_cost(np.ascontiguousarray(C, np.float32), plan.lo, plan.hi)
    return plan.results()


def resolve_cost(local_cost: str, d: int) -> str:
    if local_cost not in ("auto", "direct", "matmul"):
        raise AlignmentInputError(f"local_cost must be 'auto', 'direct' or 'matmul', got {local_cost!r}")
    return local_cost if local_cost != "auto" else ("direct" if d <= 8 else "matmul")


def starts_for(query: np.ndarray, data: np.ndarray, lo: np.ndarray, end: np.ndarray,
               which: np.ndarray, local_cost: str = "direct") -> np.ndarray:
    """Backtracked start (inclusive, relative to ``lo``) for the references in ``which``; -1 elsewhere."""
    start = np.full(len(lo), -1, np.int64)
    q = np.ascontiguousarray(query, np.float64)
    which = np.ascontiguousarray(which, np.int64)
    if local_cost == "direct":  # one compiled call, local costs recomputed inline
        K.backtrack_starts(q, data, np.ascontiguousarray(lo, np.int64), np.ascontiguousarray(end, np.int64),
                           which, start)
        return start
    for r in which:  # wide features: one BLAS call per chosen reference
        a, e = int(lo[r]), int(end[r])
        if e > 0:
            c = local_cost_matrix(q, np.asarray(data[a : a + e], np.float64), "matmul")
            start[r] = K.backtrack_start(c.astype(np.float64), e)
    return start


def subsequence_dtw(
    query: np.ndarray,
    references: Sequence[np.ndarray],
    *,
    normalize: bool = False,
    local_cost: Literal["auto", "direct", "matmul"] = "auto",
    starts: int | None = None,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Align ``query`` (H, d) to every reference (T_i, d). Returns (cost, start, end), each (N,).

    ``end`` is exclusive: the match is ``reference[start:end]``. Empty references get cost inf,
    start -1, end 0. See the module docstring for ``normalize``, ``local_cost`` and ``starts``.
    """
    q, refs = _check(query, references)
    data, offsets = flatten(refs, q.shape[1])
    if not np.isfinite(data).all():
        bad = int(np.searchsorted(offsets, np.flatnonzero(~np.isfinite(data).all(1))[0], side="right") - 1)
        raise AlignmentInputError(f"reference #{bad} holds NaN or inf values. Fix: fill lost track points first")
    lo, hi = offsets[:-1], offsets[1:]
    cost, end = align_ranges(q, data, lo, hi, local_cost=local_cost)
    finite = np.flatnonzero(np.isfinite(cost))
    if starts is None:
        which = finite
    else:
        if starts < 0:
            raise AlignmentInputError(f"starts must be None or >= 0, got {starts}")
        which = finite[np.argsort(cost[finite], kind="stable")[:starts]]
    start = starts_for(q, data, lo, end, which, resolve_cost(local_cost, q.shape[1]))
    if normalize:
        cost = cost / q.shape[0]
    return cost, start, end
