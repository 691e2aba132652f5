"""The visual filter: keep the play segments whose first and last frames look like the hand's.

    C_visual(hand, play) = ||E(hand first) - E(play first)||^2 + ||E(hand last) - E(play last)||^2
                           [+ contact_weight ||E(hand contact) - E(play contact)||^2]

E is the per-frame image embedding (DINOv2 CLS in the paper). Computed for every play segment
at once with matrix products; the top M (lowest cost) pass on to S-DTW.

The optional contact term (not in the paper) compares each side's *contact frame*: the frame of
the sub-trajectory's lowest image point in its second half (``contact_frames``), where a reach or press seen from
the front touches its object. The last frame comes after the retreat, 6-8 cm above the object;
the contact frame still shows it. Measured on dev seeds in docs/findings/retrieval.md.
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


# The contact frame is searched after this fraction of a sub-trajectory: 31% of dev play reaches start
# lower in the image than the block they go to (docs/findings/retrieval.md). Chosen on dev seeds with
# experiments/diag_touched_colour.py --skip 0 0.25 0.33 0.5. Changing it changes index_part and touch
# outputs: bump both stages' versions.
CONTACT_SKIP = 0.5


def contact_frames(rel: np.ndarray, offsets: np.ndarray, starts: np.ndarray, skip: float = CONTACT_SKIP) -> np.ndarray:
    """Each sub-trajectory's contact frame: the frame of its lowest image point (largest y; y grows
    down the image) after its first ``skip`` fraction of frames, the first such frame on ties.

    ``rel`` (N, 2) relative steps, ``offsets`` (S+1,) (sub-trajectory s is rel[offsets[s]:offsets[s+1]],
    the steps between its frames), ``starts`` (S,) its first frame -> (S,) int64 frame indices.
    ``skip`` > 0 passes over a start that lies lower in the image than the object the effector
    goes to (an arm starting near the camera).
    """
    out = np.empty(len(starts), np.int64)
    for s in range(len(starts)):
        y = np.concatenate([[0.0], np.cumsum(rel[offsets[s]:offsets[s + 1], 1], dtype=np.float64)])  # (n+1,)
        k = int(len(y) * skip)
        out[s] = int(starts[s]) + k + int(np.argmax(y[k:]))
    return out


def visual_costs(h_first: np.ndarray, h_last: np.ndarray, p_first: np.ndarray, p_last: np.ndarray,
                 first_weight: float = 1.0, extra=()) -> np.ndarray:
    """(Q, D), (Q, D), (S, D), (S, D) -> (Q, S): C_visual of every hand sub-trajectory at once.
    ``extra``: further terms (weight, hand (Q, D'), play (S, D')) added in order, each as the weight
    times the squared distance (the contact frames, the touched colours; weight 0 = no term)."""
    last = sq_dists(h_last, p_last)
    cost = last + first_weight * sq_dists(h_first, p_first) if first_weight else last
    for w, h, p in extra:
        if np.any(w):
            cost = cost + w * sq_dists(h, p)
    return cost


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
