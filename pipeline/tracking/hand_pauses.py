"""Cut a hand demo where the hand slows down: the hand's own pauses, as play is cut at the robot's.

A person's hand does not stop between subtasks, but it slows: it decelerates onto one target and
accelerates towards the next. On the tracked point's speed (px/frame, smoothed), a cut is a local
minimum below ``slow_frac`` x the log's median speed, at least ``min_len`` frames from an end and
from a slower cut. With ``n_subtasks`` (a hint from the demo's metadata) the ``n_subtasks - 1``
slowest such minima are kept; if fewer qualify, the slowest remaining minima fill in; without a
hint every qualifying minimum is a cut. Only the track is read (no ground truth).
"""
from __future__ import annotations

import numpy as np


def hand_speed(xy_px: np.ndarray, smooth: int) -> np.ndarray:
    """(T, 2) px -> (T,) px/frame: |x[t+1] - x[t]| placed at frame t + 1, moving average of ``smooth``."""
    xy = np.asarray(xy_px, np.float64)
    v = np.zeros(len(xy))
    if len(xy) > 1:
        v[1:] = np.linalg.norm(np.diff(xy, axis=0), axis=1)
        v[0] = v[1]
    if smooth > 1 and len(v) > 1:
        pad = np.pad(v, (smooth // 2, smooth - 1 - smooth // 2), mode="edge")
        v = np.convolve(pad, np.ones(smooth) / smooth, mode="valid")
    return v


def local_minima(v: np.ndarray) -> np.ndarray:
    """Interior frames where v has a strict local minimum; a flat bottom counts once, at its middle."""
    out = []
    t, n = 1, len(v)
    while t < n - 1:
        e = t
        while e + 1 < n and v[e + 1] == v[t]:  # [t, e]: a run of equal values
            e += 1
        if v[t - 1] > v[t] and e + 1 < n and v[e + 1] > v[t]:
            out.append((t + e) // 2)
        t = e + 1
    return np.asarray(out, np.int64)


def pause_cuts(xy_px: np.ndarray, n_subtasks: int | None, slow_frac: float, smooth: int, min_len: int) -> list[int]:
    """(T, 2) tracked px -> sorted cut frames (segment starts > 0), see the module doc."""
    T = len(xy_px)
    v = hand_speed(xy_px, smooth)
    moving = v[v > 1e-6]
    if T < 2 * min_len or len(moving) == 0 or n_subtasks == 1:
        return []
    thr = slow_frac * float(np.median(moving))
    mins = [int(t) for t in local_minima(v) if min_len <= t <= T - min_len]
    mins.sort(key=lambda t: (v[t], t))  # slowest first
    want = None if n_subtasks is None else n_subtasks - 1
    kept: list[int] = []
    for slow_only in (True, False):  # qualifying minima first; with a hint, fill in from the rest
        for t in mins:
            if want is not None and len(kept) >= want:
                break
            if (v[t] < thr) != slow_only or t in kept:
                continue
            if all(abs(t - c) >= min_len for c in kept):
                kept.append(t)
        if want is None:
            break
    return sorted(kept)
