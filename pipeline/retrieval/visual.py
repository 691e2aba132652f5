"""The visual filter: keep the play segments whose first and last frames look like the hand's.

    C_visual(hand, play) = ||E(hand first) - E(play first)||^2 + ||E(hand last) - E(play last)||^2

E is the per-frame image embedding (DINOv2 CLS in the paper). Computed for every play segment
at once with two matrix products; the top M (lowest cost) pass on to S-DTW.
"""
from __future__ import annotations

import numpy as np


def sq_dist(a: np.ndarray, B: np.ndarray) -> np.ndarray:
    """||a - B[s]||^2 for every row s: (D,), (S, D) -> (S,) float64, clamped at 0."""
    a64 = np.asarray(a, np.float64)
    B64 = np.asarray(B, np.float64)
    return np.maximum((B64 * B64).sum(1) - 2.0 * (B64 @ a64) + a64 @ a64, 0.0)


def sq_dists(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """||A[q] - B[s]||^2 for every pair: (Q, D), (S, D) -> (Q, S) float64, clamped at 0.

    One float32 matrix product and one pass for the row norms of B (no float64 copy of the index):
    at 1M indexed transitions (~34k segments) this is a few ms, where a per-query float64 copy of B
    took ~0.4 s (bench/bench_index_scale.py)."""
    A32 = np.ascontiguousarray(A, np.float32).reshape(len(A), -1)
    B32 = np.asarray(B, np.float32)
    bb = np.einsum("sd,sd->s", B32, B32)  # (S,)
    aa = np.einsum("qd,qd->q", A32, A32)  # (Q,)
    return np.maximum(bb[None, :] - 2.0 * (A32 @ B32.T) + aa[:, None], 0.0).astype(np.float64)


def visual_costs(h_first: np.ndarray, h_last: np.ndarray, p_first: np.ndarray, p_last: np.ndarray,
                 first_weight: float = 1.0) -> np.ndarray:
    """(Q, D), (Q, D), (S, D), (S, D) -> (Q, S): C_visual of every hand sub-trajectory at once."""
    last = sq_dists(h_last, p_last)
    return last + first_weight * sq_dists(h_first, p_first) if first_weight else last


def visual_cost(h_first: np.ndarray, h_last: np.ndarray, p_first: np.ndarray, p_last: np.ndarray,
                first_weight: float = 1.0) -> np.ndarray:
    """(D,), (D,), (S, D), (S, D) -> (S,) C_visual of one hand sub-trajectory vs every play segment.
    ``first_weight`` scales the first-frame term (1 = the paper)."""
    last = sq_dist(h_last, p_last)
    return last + first_weight * sq_dist(h_first, p_first) if first_weight else last


def top_m(cost: np.ndarray, m: int) -> np.ndarray:
    """Indices of the ``m`` lowest costs, sorted by cost (ties by index). All if m >= len(cost)."""
    n = len(cost)
    if m >= n:
        return np.argsort(cost, kind="stable")
    part = np.argpartition(cost, m - 1)[:m]
    return part[np.lexsort((part, cost[part]))]
