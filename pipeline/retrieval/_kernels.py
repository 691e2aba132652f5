"""Numba kernels of the subsequence-DTW engine. Private: use ``pipeline.retrieval.sdtw``.

Recurrence (query index i = 1..H, reference index j = 1..T, both 1-based here):

    D(0, j) = 0                  free start anywhere in the reference
    D(i, 0) = BIG  (i >= 1)
    D(i, j) = c(i, j) + min(D(i-1, j-1), D(i-1, j), D(i, j-1))     steps (1,1), (1,0), (0,1)
    cost    = min_j D(H, j),  end = argmin_j + 1 (exclusive, 0-based)   free end

``c`` is the Euclidean distance. ``BIG`` is finite (not inf) so fastmath stays well defined.

SIMD layout: references are sorted by length and packed ``LANES`` to a group. A group is stored
time-major, ``X[t, k, lane]`` (steps, d, LANES), so the innermost loop runs over LANES
independent references at once and compiles to vector instructions. The DP keeps one column
``D[i, lane]`` (H+1, LANES) and walks the group's time axis column by column.
"""
from __future__ import annotations

import numpy as np
from numba import njit

LANES = 16  # references per SIMD group: one AVX-512 register of float32, or two AVX2 ones
BIG = np.float32(1e30)


@njit(cache=True)
def plan_groups(lo, hi, order, lens_out, goff_out, glen_out):
    """Lane groups for references ``order`` (ids by decreasing length).

    Lane l of group g holds reference ``order[g * LANES + l]``, or nothing (length 0) past the
    end. Fills per-slot lengths, each group's first step in the packed arrays and its length.
    """
    n_ref = order.shape[0]
    total = 0
    for g in range(goff_out.shape[0]):
        r0 = order[g * LANES]
        glen_out[g] = hi[r0] - lo[r0]  # the longest of the group (sorted)
        goff_out[g] = total
        total += glen_out[g]
        for lane in range(LANES):
            slot = g * LANES + lane
            lens_out[slot] = 0
            if slot < n_ref:
                r = order[slot]
                lens_out[slot] = hi[r] - lo[r]
    return total


@njit(cache=True)
def pack_lanes(data, lo, hi, order, goff, glen):
    """References ``data[lo[r]:hi[r]]`` (rows of a flat (n, d) array) -> X (steps, d, LANES)."""
    d = data.shape[1]
    n_ref = order.shape[0]
    total = 0
    for g in range(goff.shape[0]):
        total += glen[g]
    X = np.zeros((total, d, LANES), np.float32)
    for g in range(goff.shape[0]):
        for lane in range(LANES):
            slot = g * LANES + lane
            if slot >= n_ref:
                continue
            r = order[slot]
            a, b = lo[r], hi[r]
            for t in range(b - a):
                for k in range(d):
                    X[goff[g] + t, k, lane] = data[a + t, k]
    return X


@njit(cache=True, fastmath=True)
def sdtw_xy(q, X, goff, glen, lens, cost_out, end_out):
    """d = 2: local cost computed inline. q (H, 2); X (steps, 2, LANES); results per lane slot."""
    H = q.shape[0]
    D = np.empty((H + 1, LANES), np.float32)
    diag = np.empty(LANES, np.float32)
    best = np.empty(LANES, np.float32)
    bend = np.empty(LANES, np.int64)
    qx = q[:, 0].copy()
    qy = q[:, 1].copy()
    for g in range(goff.shape[0]):
        D[0, :] = 0.0
        D[1:, :] = BIG
        best[:] = BIG
        bend[:] = 0
        base = goff[g]
        for t in range(glen[g]):
            diag[:] = 0.0  # D(0, t-1)
            for i in range(1, H + 1):
                a, b = qx[i - 1], qy[i - 1]
                for lane in range(LANES):
                    dx = a - X[base + t, 0, lane]
                    dy = b - X[base + t, 1, lane]
                    c = np.sqrt(dx * dx + dy * dy)
                    left = D[i, lane]
                    m = min(diag[lane], min(D[i - 1, lane], left))
                    diag[lane] = left
                    D[i, lane] = c + m
            for lane in range(LANES):
                v = D[H, lane]
                if t < lens[g * LANES + lane] and v < best[lane]:
                    best[lane] = v
                    bend[lane] = t + 1
        for lane in range(LANES):
            cost_out[g * LANES + lane] = best[lane]
            end_out[g * LANES + lane] = bend[lane]


@njit(cache=True)
def pack_cost(C, lo, hi, order, goff, glen):
    """Local-cost matrix C (H, n), reference r in columns [lo[r], hi[r]) -> (steps, H, LANES)."""
    H = C.shape[0]
    n_ref = order.shape[0]
    total = 0
    for g in range(goff.shape[0]):
        total += glen[g]
    P = np.zeros((total, H, LANES), np.float32)
    for g in range(goff.shape[0]):
        for lane in range(LANES):
            slot = g * LANES + lane
            if slot >= n_ref:
                continue
            r = order[slot]
            a, b = lo[r], hi[r]
            for t in range(b - a):
                for i in range(H):
                    P[goff[g] + t, i, lane] = C[i, a + t]
    return P


@njit(cache=True, fastmath=True)
def sdtw_cost(P, goff, glen, lens, cost_out, end_out):
    """Any d: precomputed local costs P (steps, H, LANES). Same DP as ``sdtw_xy``."""
    H = P.shape[1]
    D = np.empty((H + 1, LANES), np.float32)
    diag = np.empty(LANES, np.float32)
    best = np.empty(LANES, np.float32)
    bend = np.empty(LANES, np.int64)
    for g in range(goff.shape[0]):
        D[0, :] = 0.0
        D[1:, :] = BIG
        best[:] = BIG
        bend[:] = 0
        base = goff[g]
        for t in range(glen[g]):
            diag[:] = 0.0
            for i in range(1, H + 1):
                for lane in range(LANES):
                    left = D[i, lane]
                    m = min(diag[lane], min(D[i - 1, lane], left))
                    diag[lane] = left
                    D[i, lane] = P[base + t, i - 1, lane] + m
            for lane in range(LANES):
                v = D[H, lane]
                if t < lens[g * LANES + lane] and v < best[lane]:
                    best[lane] = v
                    bend[lane] = t + 1
        for lane in range(LANES):
            cost_out[g * LANES + lane] = best[lane]
            end_out[g * LANES + lane] = bend[lane]


@njit(cache=True)
def backtrack_start(c, end):
    """Start (0-based, inclusive) of the optimal path ending at ``end`` (exclusive).

    ``c`` (H, T) float64 local costs of one reference. Recomputes the full DP (H+1, end+1) and
    walks back; ties prefer the diagonal, then the vertical step (shorter windows).
    """
    H = c.shape[0]
    D = np.empty((H + 1, end + 1), np.float64)
    D[0, :] = 0.0
    D[1:, 0] = 1e300
    for i in range(1, H + 1):
        for j in range(1, end + 1):
            D[i, j] = c[i - 1, j - 1] + min(D[i - 1, j - 1], min(D[i - 1, j], D[i, j - 1]))
    i, j = H, end
    while i > 1:
        dg, up, lf = D[i - 1, j - 1], D[i - 1, j], D[i, j - 1]
        if dg <= up and dg <= lf:
            i -= 1
            j -= 1
        elif up <= lf:
            i -= 1
        else:
            j -= 1
    return j - 1


@njit(cache=True)
def backtrack_starts(q, data, lo, end, which, start_out):
    """``backtrack_start`` for every reference in ``which`` with direct Euclidean local costs.

    q (H, d) float64, data (n, d) rows; reference r is data[lo[r]:lo[r] + end[r]]. One call for
    all of them (small d: the local costs are cheap to recompute inline).
    """
    H, d = q.shape
    for w in range(which.shape[0]):
        r = which[w]
        e = end[r]
        if e <= 0:
            continue
        c = np.empty((H, e), np.float64)
        for i in range(H):
            for j in range(e):
                acc = 0.0
                for k in range(d):
                    diff = q[i, k] - data[lo[r] + j, k]
                    acc += diff * diff
                c[i, j] = np.sqrt(acc)
        start_out[r] = backtrack_start(c, e)
