"""Top-K selection across the candidates of every hand sub-trajectory, without overlaps.

Candidates come from all queries (hand sub-trajectories) of one demo. They are ranked by cost
(ties: query, then segment, then start -- deterministic). Walking down that ranking, a window is
kept unless it overlaps an already kept window of the same play segment (two queries often
match the same stretch of play); that keeps the retrieved set free of duplicated frames.

With ``quotas`` (query -> count; ``per_query=True`` in the retrieve params gives each query K),
a first pass keeps at most that many windows per query, so a multi-step demo such as ``cook``
gets windows for every subtask; slots a query cannot fill go to the best of the rest.
"""
from __future__ import annotations

import numpy as np


def select_top_k(seg: np.ndarray, window: np.ndarray, cost: np.ndarray, query: np.ndarray, k: int,
                 quotas: dict[int, int] | None = None) -> np.ndarray:
    """Indices into the candidates (sorted best first) of at most ``k`` non-overlapping windows.

    ``seg`` (n,) play segment ids, ``window`` (n, 2) frames [start, end), ``cost`` (n,), ``query`` (n,).
    ``quotas`` (query -> count): a first pass keeps at most that many per query, a second fills to k.
    """
    o = np.lexsort((window[:, 0], seg, query, cost))
    order = o[np.isfinite(cost[o])].tolist()
    kept: list[int] = []
    taken: dict[int, list[tuple[int, int]]] = {}
    per_query: dict[int, int] = {}

    def take(c: int) -> None:
        a, b = int(window[c, 0]), int(window[c, 1])
        spans = taken.setdefault(int(seg[c]), [])
        if any(a < e and s < b for s, e in spans):  # [a, b) and [s, e) intersect
            return
        spans.append((a, b))
        kept.append(c)
        per_query[int(query[c])] = per_query.get(int(query[c]), 0) + 1

    if quotas:
        room = sum(quotas.values())
        for c in order:
            if len(kept) >= min(k, room):  # every quota filled: the rest cannot be taken in this pass
                break
            if per_query.get(int(query[c]), 0) < quotas.get(int(query[c]), 0):
                take(c)
    chosen = set(kept)
    for c in order:
        if len(kept) >= k:
            break
        if c not in chosen:
            take(c)
    rank = {c: i for i, c in enumerate(order)}
    return np.asarray(sorted(kept, key=rank.__getitem__), np.int64)  # best first
