"""Scoring retrieved sets against ground truth: precision@K per demo, grouped like the paper.

A retrieved window is relevant when its play ground-truth label (majority of non-idle frames,
``labels.window_label``) equals the label of the hand sub-trajectory it matched (the same rule
over the hand demo's frames). For a single-task demo that is the demonstrated task; for a
``cook`` demo it is the subtask that sub-trajectory performs.

Groups: ``standard`` demos (no camera shift, not OOD) -> ``precision[method][task]``;
camera-shifted ones -> ``camera_shift[method][axis][degrees]`` (mean over tasks; per task, like the
paper's Table 2, in ``camera_shift_by_task[method][task][axis][degrees]``); OOD ones ->
``ood[method][task]``. Several demos in one cell (demo seeds; for a camera shift also tasks)
are averaged (mean relevant count, 2 decimals); ``spread`` gives each cell's mean, std
(population), min, max and n demos, in the same nesting. ``hand_boundary_f1[task]``: how well
the ``hand`` method's sub-trajectories (its query windows) cut multi-step demos, against the
sim's subtask switches (+-``tol_steps`` frames), pooled over the task's standard demos and per demo.
"""
from __future__ import annotations

from collections import defaultdict

import numpy as np

from pipeline.retrieval import labels as L
from pipeline.tracking.scoring import f1, match_boundaries, true_switches
from schemas.artefact import Artefact


def demo_name(gt_hand: Artefact, retrieved: Artefact | None = None) -> str:
    """Task name of a hand demo: ground-truth meta, retrieved meta, else its labels in order."""
    scene = gt_hand.meta.get("scene") or {}
    for v in (gt_hand.meta.get("task"), scene.get("task"), retrieved.meta.get("task") if retrieved else None):
        if v:
            return str(v)
    ids, labels = L.task_ids(gt_hand), list(gt_hand.meta.get("labels", []))
    seen = [labels[i] for i in dict.fromkeys(ids[(ids >= 0) & (ids < len(labels))].tolist())]
    return "+".join(seen) if seen else "unknown"


def condition(gt_hand: Artefact) -> tuple[str, str | None, int | None]:
    """('standard' | 'shift' | 'ood', axis, degrees) from the ground truth's scene."""
    scene = gt_hand.meta.get("scene") or {}
    deg = int(round(float(scene.get("camera_shift_deg") or 0)))
    if scene.get("ood"):
        return "ood", None, None
    if deg:
        return "shift", str(scene.get("axis") or "yaw"), deg
    return "standard", None, None


def n_relevant(ret: Artefact, gt_play: dict[str, Artefact], gt_hand: Artefact, k: int) -> int:
    """How many of the first k retrieved windows are relevant."""
    h_ids, h_labels = L.task_ids(gt_hand), list(gt_hand.meta.get("labels", []))
    fallback = L.demo_task(gt_hand)
    qwin = ret.arrays.get("query_window", np.zeros((0, 2), np.int64))
    targets = [L.window_label(h_ids, h_labels, int(a), int(b)) or fallback for a, b in qwin]
    log_ids = ret.meta["log_ids"]
    cache: dict[str, tuple[np.ndarray, list[str]]] = {}
    n = 0
    for r in range(min(k, len(ret.arrays["cost"]))):
        lid = log_ids[int(ret.arrays["log_index"][r])]
        if lid not in gt_play:
            continue
        if lid not in cache:
            cache[lid] = (L.task_ids(gt_play[lid]), list(gt_play[lid].meta.get("labels", [])))
        q = int(ret.arrays["query"][r])
        target = targets[q] if q < len(targets) else fallback
        a, b = map(int, ret.arrays["window"][r])
        n += int(target is not None and L.window_label(*cache[lid], a, b) == target)
    return n


def _mean(xs: list[int]) -> float | int:
    m = float(np.mean(xs))
    return int(m) if m.is_integer() else round(m, 2)


def _spread(xs: list[float]) -> dict:
    a = np.asarray(xs, np.float64)
    return {"mean": round(float(a.mean()), 2), "std": round(float(a.std()), 2), "min": float(a.min()),
            "max": float(a.max()), "n": int(a.size)}


def _boundaries(ret: Artefact, gt: Artefact, tol_steps: int) -> tuple[int, int, int] | None:
    """(tp, fp, fn) of the retrieved set's query-window starts vs the demo's subtask switches."""
    if "primitive_index" not in gt.arrays or "query_window" not in ret.arrays:
        return None
    true = true_switches(gt.arrays["primitive_index"])
    if not true:
        return None
    pred = [int(a) for a in np.asarray(ret.arrays["query_window"])[1:, 0]]
    return match_boundaries(pred, true, tol_steps)


def score(retrieved: dict[str, dict[str, Artefact]], gt_play: dict[str, Artefact],
          gt_hand: dict[str, Artefact], k: int, tol_steps: int = 2) -> dict:
    """{method: {hand log id: retrieved}} -> the report's JSON."""
    bounds: dict = defaultdict(lambda: [[0, 0, 0], []])  # task -> pooled (tp, fp, fn), per-demo F1
    prec: dict = defaultdict(lambda: defaultdict(list))
    shift: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(list)))
    ood: dict = defaultdict(lambda: defaultdict(list))
    by_task: dict = defaultdict(lambda: defaultdict(lambda: defaultdict(dict)))  # method, task, axis, deg
    demos = []
    for method, per_log in retrieved.items():
        for lid, ret in sorted(per_log.items()):
            gt = gt_hand.get(lid)
            if gt is None or "task_id" not in gt.arrays:
                continue
            task, (cond, axis, deg) = demo_name(gt, ret), condition(gt)
            n = n_relevant(ret, gt_play, gt, k)
            demos.append({"log_id": lid, "method": method, "task": task, "condition": cond,
                          "axis": axis, "deg": deg, "n_relevant": n, "n_retrieved": min(k, len(ret.arrays["cost"]))})
            if cond == "standard":
                prec[method][task].append(n)
                got = _boundaries(ret, gt, tol_steps) if method == "hand" else None
                if got is not None:
                    bounds[task][0] = [a + b for a, b in zip(bounds[task][0], got)]
                    bounds[task][1].append(f1(*got))
            elif cond == "shift":
                shift[method][axis][str(deg)].append(n)
                by_task[method][task][axis].setdefault(str(deg), []).append(n)
            else:
                ood[method][task].append(n)
    spread = {
        "precision": {m: {t: _spread(v) for t, v in sorted(d.items())} for m, d in prec.items()},
        "camera_shift": {m: {a: {g: _spread(v) for g, v in sorted(dd.items(), key=lambda x: int(x[0]))}
                             for a, dd in sorted(d.items())} for m, d in shift.items()},
        "ood": {m: {t: _spread(v) for t, v in sorted(d.items())} for m, d in ood.items()},
    }
    hand_f1 = {t: {"f1": round(f1(*c), 4), "tp_fp_fn": c, "per_demo": [round(x, 4) for x in per],
                   "tol_steps": tol_steps} for t, (c, per) in sorted(bounds.items())}
    return {
        "k": k,
        "spread": spread,
        "hand_boundary_f1": hand_f1,
        "precision": {m: {t: _mean(v) for t, v in sorted(d.items())} for m, d in prec.items()},
        "camera_shift": {m: {a: {g: _mean(v) for g, v in sorted(dd.items(), key=lambda x: int(x[0]))}
                             for a, dd in sorted(d.items())} for m, d in shift.items()},
        "ood": {m: {t: _mean(v) for t, v in sorted(d.items())} for m, d in ood.items()},
        "camera_shift_by_task": {m: {t: {a: {g: _mean(v) for g, v in sorted(dd.items(), key=lambda x: int(x[0]))}
                                         for a, dd in sorted(ax.items())}
                                     for t, ax in sorted(d.items())} for m, d in by_task.items()},
        "demos": demos,
    }
