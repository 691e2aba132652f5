"""The S-DTW engine against independent implementations: brute force and dtaidistance."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.retrieval import AlignmentInputError, subsequence_dtw


def _dtw(q: np.ndarray, r: np.ndarray) -> float:
    """Plain DTW, both ends anchored, steps (1,0), (0,1), (1,1), Euclidean cost (pure numpy)."""
    c = np.linalg.norm(q[:, None, :] - r[None, :, :], axis=-1)
    D = np.full((len(q) + 1, len(r) + 1), np.inf)
    D[0, 0] = 0.0
    for i in range(1, len(q) + 1):
        for j in range(1, len(r) + 1):
            D[i, j] = c[i - 1, j - 1] + min(D[i - 1, j - 1], D[i - 1, j], D[i, j - 1])
    return D[-1, -1]


def _brute(q: np.ndarray, r: np.ndarray) -> tuple[float, int, int]:
    """min over every window r[s:e] of DTW(q, r[s:e]): O(T^2) DTWs."""
    best = (np.inf, -1, 0)
    for s in range(len(r)):
        for e in range(s + 1, len(r) + 1):
            v = _dtw(q, r[s:e])
            if v < best[0] - 1e-12:
                best = (v, s, e)
    return best


@pytest.mark.parametrize("d", [2, 3])  # d = 1 has exact ties (|a-b| is piecewise linear)
def test_matches_brute_force(d):
    rng = np.random.default_rng(d)
    q = rng.normal(size=(5, d))
    # lengths 1..12 (many shorter than the query), 37 references: more than two SIMD groups
    refs = [rng.normal(size=(int(n), d)) for n in rng.integers(1, 13, 37)]
    cost, start, end = subsequence_dtw(q, refs)
    assert cost.shape == start.shape == end.shape == (37,)
    for n, r in enumerate(refs):
        c, s, e = _brute(q, r)
        assert cost[n] == pytest.approx(c, rel=1e-5, abs=1e-5), n
        assert (start[n], end[n]) == (s, e), n


def test_matches_dtaidistance_subsequence():
    dtw_ndim = pytest.importorskip("dtaidistance.dtw_ndim")
    rng = np.random.default_rng(7)
    q = rng.normal(size=(9, 2))
    refs = [rng.normal(size=(int(n), 2)) for n in rng.integers(3, 60, 40)]
    cost, _, end = subsequence_dtw(q, refs)
    for n, r in enumerate(refs):
        # psi relaxation on the reference's start and end, zero penalty: subsequence DTW
        _, P = dtw_ndim.warping_paths(q, r, penalty=0, psi=[0, 0, len(r), len(r)], psi_neg=False,
                                      inner_dist="euclidean")
        row = P[-1, 1:]
        assert cost[n] == pytest.approx(row.min(), rel=1e-5)
        assert end[n] == int(np.argmin(row)) + 1


def test_self_match_is_zero_not_nan():
    rng = np.random.default_rng(0)
    q = rng.normal(size=(12, 2)).astype(np.float32)
    hay = np.concatenate([rng.normal(size=(7, 2)), q, rng.normal(size=(5, 2))]).astype(np.float32)
    cost, start, end = subsequence_dtw(q, [q, hay])
    assert np.all(cost == 0.0)
    assert start.tolist() == [0, 7] and end.tolist() == [12, 19]
    wide = rng.normal(size=(10, 384)).astype(np.float32)  # STRAP width, matmul local cost with clamp
    cost, start, end = subsequence_dtw(wide, [wide, wide[2:8]], local_cost="matmul")
    assert np.isfinite(cost).all() and cost[0] < 0.1 * cost[1]
    assert (start[0], end[0]) == (0, 10)


def test_shorter_reference_than_query_matches():
    q = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 0.0], [2.0, 0.0]])
    cost, start, end = subsequence_dtw(q, [np.array([[1.0, 0.0]]), np.zeros((0, 2))])
    assert cost[0] == pytest.approx(2.0) and (start[0], end[0]) == (0, 1)
    assert np.isinf(cost[1]) and start[1] == -1 and end[1] == 0  # empty reference


def test_normalize_and_partial_starts():
    rng = np.random.default_rng(3)
    q = rng.normal(size=(8, 2))
    refs = [rng.normal(size=(20, 2)) for _ in range(30)]
    c0, s0, e0 = subsequence_dtw(q, refs)
    c1, s1, e1 = subsequence_dtw(q, refs, normalize=True, starts=5)
    np.testing.assert_allclose(c1, c0 / 8, rtol=1e-6)
    top = np.argsort(c0)[:5]
    assert (s1[top] == s0[top]).all() and (s1 >= 0).sum() == 5 and (e1 == e0).all()


def test_matmul_and_direct_agree():
    rng = np.random.default_rng(4)
    q = rng.normal(size=(6, 16))
    refs = [rng.normal(size=(int(n), 16)) for n in rng.integers(4, 30, 20)]
    a = subsequence_dtw(q, refs, local_cost="direct")
    b = subsequence_dtw(q, refs, local_cost="matmul")
    np.testing.assert_allclose(a[0], b[0], rtol=1e-4)
    assert (a[1] == b[1]).all() and (a[2] == b[2]).all()


@pytest.mark.parametrize("query, refs, match", [
    (np.zeros((0, 2)), [np.zeros((3, 2))], "non-empty"),
    (np.zeros((3, 2)), [np.zeros((3, 3))], "reference #0"),
    (np.full((3, 2), np.nan), [np.zeros((3, 2))], "NaN"),
    (np.zeros((3, 2)), [np.zeros((3, 2)), np.array([[0.0, np.inf]])], "reference #1"),
])
def test_bad_inputs_say_what(query, refs, match):
    with pytest.raises(AlignmentInputError, match=match):
        subsequence_dtw(query, refs)
