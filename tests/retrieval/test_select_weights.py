"""Top-K with overlap removal, the visual filter and the cost weights."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.retrieval.select import select_top_k
from pipeline.retrieval.visual import top_m, visual_cost
from pipeline.retrieval.weights import W_MAX, W_MIN, cost_weights


def test_overlapping_windows_of_one_segment_are_removed():
    seg = np.array([0, 0, 1, 0, 2])
    window = np.array([[0, 10], [5, 12], [5, 12], [10, 14], [0, 3]])  # [start, end)
    cost = np.array([1.0, 2.0, 3.0, 4.0, np.inf])
    query = np.array([0, 1, 1, 2, 0])
    keep = select_top_k(seg, window, cost, query, k=10)
    # #1 overlaps #0 on segment 0; #3 starts where #0 ends (end exclusive): no overlap; inf dropped
    assert keep.tolist() == [0, 2, 3]
    assert select_top_k(seg, window, cost, query, k=2).tolist() == [0, 2]


def test_quotas_give_every_subtask_its_share():
    # query 0 has the 6 cheapest windows; without quotas query 1 gets nothing
    seg = np.arange(9)
    window = np.tile([[0, 10]], (9, 1))
    cost = np.array([1, 2, 3, 4, 5, 6, 50, 60, 70], float)
    query = np.array([0, 0, 0, 0, 0, 0, 1, 1, 1])
    assert set(query[select_top_k(seg, window, cost, query, k=4)]) == {0}
    keep = select_top_k(seg, window, cost, query, 4, {0: 2, 1: 2})
    assert keep.tolist() == [0, 1, 6, 7]  # best first within the kept set
    # a query with too few candidates leaves its slots to the best of the rest
    keep = select_top_k(seg, window, cost, query, 8, {0: 4, 1: 4})
    assert sorted(query[keep].tolist()) == [0, 0, 0, 0, 0, 1, 1, 1]


def test_visual_filter_cost_and_top_m():
    rng = np.random.default_rng(0)
    pf, pl = rng.normal(size=(50, 8)), rng.normal(size=(50, 8))
    hf, hl = pf[17] + 0.01, pl[17] - 0.01
    c = visual_cost(hf, hl, pf, pl)
    want = ((pf - hf) ** 2).sum(1) + ((pl - hl) ** 2).sum(1)
    np.testing.assert_allclose(c, want, rtol=1e-9, atol=1e-9)
    assert (c >= 0).all() and top_m(c, 1).tolist() == [17]
    top = top_m(c, 10)
    assert top.tolist() == np.argsort(c, kind="stable")[:10].tolist()
    assert len(top_m(c, 500)) == 50


def test_weights_range_order_and_degenerate_sets():
    cost = np.array([0.5, 1.0, 2.0, 4.0])
    w = cost_weights(cost)
    assert w[0] == pytest.approx(W_MAX) and w[-1] == pytest.approx(W_MIN)
    assert np.all(np.diff(w) < 0)  # lower cost, higher weight
    np.testing.assert_allclose(cost_weights(cost * 1000), w)  # scale-free
    assert cost_weights(np.array([3.0, 3.0])).tolist() == [1.0, 1.0]
    assert cost_weights(np.array([2.0])).tolist() == [1.0]
    assert cost_weights(np.zeros(0)).shape == (0,)
