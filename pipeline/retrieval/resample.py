"""Optional speed normalisation of relative paths: resample at uniform arc length.

A hand moves 0.6-1.7x as fast as the robot, so its relative steps are longer and fewer. DTW
warps time but cannot rescale step vectors, so raw relative steps (the paper's representation;
``resample_step = 0``) pay for speed differences. With ``step > 0`` (default 0.02) every path is
re-traced at points spaced ``step`` apart along its arc (normalised image units) and differenced
again: steps of constant length whose directions carry the shape; pauses vanish; a path's
length is its step count. ``frame_of[m] = [a, b)`` are the original steps that resampled step m spans, so a match
``[s, e)`` in resampled steps covers original steps ``[frame_of[s, 0], frame_of[e - 1, 1])``.

Vectorised over all segments at once (no Python loop over references).
"""
from __future__ import annotations

import numpy as np


def resample(rel: np.ndarray, lo: np.ndarray, hi: np.ndarray, step: float):
    """Paths ``rel[lo[r]:hi[r]]`` (rows of (N, 2) steps) -> (rel2 (M, 2) float32, lo2, hi2, frame_of (M, 2)).

    ``frame_of[m]``: the original steps [from, to) (relative to the path's ``lo``) that resampled
    step m spans. A path shorter than ``step`` becomes one step: its whole displacement.
    """
    lo = np.asarray(lo, np.int64)
    hi = np.asarray(hi, np.int64)
    n = hi - lo
    rows = np.repeat(lo - np.concatenate([[0], np.cumsum(n)[:-1]]), n) + np.arange(int(n.sum()))
    d = np.asarray(rel[rows], np.float64)  # (n_tot, 2) this subset's steps, path after path
    length = np.linalg.norm(d, axis=1)
    csum = np.concatenate([[0.0], np.cumsum(length)])  # global arc length at every step start
    first = np.concatenate([[0], np.cumsum(n)])  # each path's first row in d
    total = csum[first[1:]] - csum[first[:-1]]  # (R,) arc length of each path
    m = np.where(n > 0, np.maximum(np.floor(total / step).astype(np.int64), 1), 0)  # resampled steps per path
    owner = np.repeat(np.arange(len(n)), m + (n > 0))  # m + 1 points per non-empty path
    k = np.arange(len(owner)) - np.repeat(np.concatenate([[0], np.cumsum(m + (n > 0))[:-1]]), m + (n > 0))
    arc = np.minimum(k * step, total[owner])
    arc = np.where(k == m[owner], total[owner], arc)  # last point: the path's end
    g = csum[first[owner]] + arc  # global arc position of every point
    pos = np.searchsorted(csum, g, side="right") - 1  # step whose start is at or before the point
    pos = np.clip(pos, first[owner], np.maximum(first[owner + 1] - 1, first[owner]))
    frac = np.where(length[pos] > 0, (g - csum[pos]) / np.where(length[pos] > 0, length[pos], 1.0), 0.0)
    xy0 = np.cumsum(d, axis=0) - d  # position at the start of every step, per global chain
    start_xy = xy0[first[owner]]
    pts = xy0[pos] + np.clip(frac, 0, 1)[:, None] * d[pos] - start_xy  # (P, 2) relative to path start
    keep = np.ones(len(owner), bool)
    keep[np.concatenate([[0], np.cumsum(m + (n > 0))])[:-1][n > 0]] = False  # a point with a predecessor
    rel2 = (pts[1:] - pts[:-1])[keep[1:]].astype(np.float32)
    local = pos - first[owner]  # step index within its own path
    frame_of = np.stack([local[:-1], local[1:] + 1], 1)[keep[1:]]  # (M, 2) original steps [from, to)
    hi2 = np.cumsum(m)
    lo2 = hi2 - m
    return rel2, lo2, hi2, frame_of.astype(np.int64)
