"""Ground-truth labels of frame windows: scoring and the oracle only, never a method input.

A window's label is the majority task label over its non-idle frames (task_id >= 0); a window
that is idle throughout has no label (None). Ties go to the lower label id.
"""
from __future__ import annotations

import numpy as np

from schemas.artefact import Artefact


def task_ids(gt: Artefact) -> np.ndarray:
    """(T,) int64 per-frame label index into gt.meta['labels']; -1 = idle. Accepts (T,) or (T, 1)."""
    return np.rint(np.asarray(gt.arrays["task_id"], np.float64).reshape(-1)).astype(np.int64)


def window_label(ids: np.ndarray, labels: list[str], start: int, end: int) -> str | None:
    """Majority non-idle label name over frames [start, end), or None."""
    w = ids[max(start, 0) : max(end, 0)]
    w = w[(w >= 0) & (w < len(labels))]
    if w.size == 0:
        return None
    return labels[int(np.bincount(w).argmax())]


def demo_task(gt_hand: Artefact) -> str | None:
    """The hand demo's task: meta 'task' if the ground truth names it, else its majority label."""
    task = gt_hand.meta.get("task") or (gt_hand.meta.get("scene") or {}).get("task")
    if task:
        return str(task)
    ids = task_ids(gt_hand)
    return window_label(ids, list(gt_hand.meta.get("labels", [])), 0, len(ids))
