"""Top-K selection across the candidates of every hand sub-trajectory, without overlaps.

Candidates come from all queries (hand sub-trajectories) of one demo. They are ranked by cost
(ties: query, then segment, then start -- deterministic). Walking down that ranking, a window is
kept unless it overlaps an already kept window of the same play segment (two queries often
match the same stretch of play); that keeps the retrieved set free of duplicated frames.
"""
from __future__ import annotations

import numpy as np


def select_top_k(seg: np.ndarray, window: np.ndarray, cost: np.ndarray, query: np.ndarray, k: int) -> np.ndarray:
    """Indices into the candidates (sorted best first) of at most ``k`` non-overlapping windows.

    ``seg`` (n,) play segment ids, ``window`` (n, 2) frames [start, end), ``cost`` (n,), ``query`` (n,).
    """
    order = np.lexsort((window[:, 0], seg, query, cost))
    kept: list[int] = []
    taken: dict[int, list[tuple[int, int]]] = {}
    for c in order:
        if len(kept) >= k:
            break
        if not np.isfinite(cost[c]):
            continue
        a, b = int(window[c, 0]), int(window[c, 1])
        spans = taken.setdefault(int(seg[c]), [])
        if any(a < e and s < b for s, e in spans):  # [a, b) and [s, e) intersect
            continue
        spans.append((a, b))
        kept.append(int(c))
    return np.asarray(kept, np.int64)
