"""Scoring tracks and segments against simulator ground truth (report_tracking only).

Track error: Euclidean px distance between the (filled) track and ``px/<camera>`` on the frames
where ``visible/<camera>`` says the point is in view and unoccluded. Boundaries: the ground-truth
task switches come from ``primitive_index`` (-1 in pauses): between two consecutive primitives the
switch is the middle frame of the pause separating them (the frame of the change if none), the
same placement the segment stage uses; a predicted boundary (segment start > 0) matches a true one
within +-``tol_steps``, one to one, nearest first.
"""
from __future__ import annotations

import numpy as np

LOG_KINDS = ("play", "hand", "hand_shifted", "hand_ood")


def log_kind(kind: str, scene: dict) -> str:
    """'play' | 'hand' | 'hand_shifted' | 'hand_ood' from the track's kind and the sim scene meta."""
    if kind == "play":
        return "play"
    named = str(scene.get("kind", "")) if isinstance(scene, dict) else ""
    if named in LOG_KINDS:
        return named
    if not isinstance(scene, dict):
        return "hand"
    if any(bool(v) for k, v in scene.items() if "ood" in k.lower()) or "ood" in named:
        return "hand_ood"
    for k, v in scene.items():
        if "shift" in k.lower() and isinstance(v, (int, float)) and not isinstance(v, bool) and abs(v) > 1e-9:
            return "hand_shifted"
    return "hand_shifted" if "shift" in named else "hand"


def track_errors(xy_px: np.ndarray, gt_px: np.ndarray, gt_visible: np.ndarray, debias: bool = False) -> np.ndarray:
    """-> (n,) px errors over the ground-truth-visible frames with finite ground truth.

    ``debias``: first remove the log's mean offset (track - truth), leaving the tracking error
    apart from a constant pointing offset (which relative paths never see)."""
    vis = np.asarray(gt_visible, np.float64).reshape(len(gt_px), -1)[:, 0] > 0.5
    ok = vis & np.isfinite(gt_px).all(axis=1)
    d = xy_px[ok].astype(np.float64) - gt_px[ok].astype(np.float64)  # (n, 2) px
    if debias and len(d):
        d = d - d.mean(axis=0)
    return np.linalg.norm(d, axis=1)


def true_switches(primitive_index: np.ndarray) -> list[int]:
    """(T,) primitive id per frame, -1 in pauses -> switch frames between consecutive primitives."""
    prim = np.asarray(primitive_index, np.float64).reshape(-1)
    prim = np.where(np.isfinite(prim), prim, -1).round().astype(int)
    runs = []  # (start, end, id) of runs of one primitive id >= 0
    t = 0
    while t < len(prim):
        if prim[t] < 0:
            t += 1
            continue
        s = t
        while t < len(prim) and prim[t] == prim[s]:
            t += 1
        runs.append((s, t, prim[s]))
    return [(e0 + s1) // 2 if s1 > e0 else s1 for (_, e0, _), (s1, _, _) in zip(runs[:-1], runs[1:])]


def match_boundaries(pred: list[int], true: list[int], tol_steps: int = 2) -> tuple[int, int, int]:
    """-> (true positives, false positives, false negatives), one-to-one, nearest pairs first."""
    pairs = sorted((abs(p - t), i, j) for i, p in enumerate(pred) for j, t in enumerate(true) if abs(p - t) <= tol_steps)
    used_p, used_t = set(), set()
    for _, i, j in pairs:
        if i not in used_p and j not in used_t:
            used_p.add(i)
            used_t.add(j)
    tp = len(used_p)
    return tp, len(pred) - tp, len(true) - tp


def f1(tp: int, fp: int, fn: int) -> float | None:
    if tp + fp + fn == 0:
        return None
    return 2 * tp / (2 * tp + fp + fn)
