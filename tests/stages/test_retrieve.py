"""The retrieve stage: artefact layout, params and bad inputs."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError, HandError
from pipeline.retrieval import synthetic as S
from pipeline.retrieval.index import IndexView
from pipeline.retrieval.weights import W_MAX, W_MIN
from pipeline.stages import index as I
from pipeline.stages import retrieve as R
from schemas.artefact import Artefact
from schemas.layouts import RETRIEVED


@pytest.fixture(scope="module")
def setup():
    rng = np.random.default_rng(11)
    plays = {f"p{i}": S.play_log(rng, 12) for i in range(4)}
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": p[0], "embed": p[1]}) for lid, p in plays.items()}
    index = I.in_memory(parts)
    demo = S.hand_demo(rng, (3, 1, 2))  # a three-subtask demo, like cook
    inputs = {"paths": demo[0], "embed": demo[1], "segment": demo[2], "index": index, "parts": parts,
              "gt_play": {lid: p[3] for lid, p in plays.items()}, "gt_hand": demo[3]}
    return index, inputs


@pytest.mark.parametrize("method", ["hand", "hand_no_vf", "strap", "random", "oracle"])
def test_layout(setup, method):
    index, inputs = setup
    out = R.run(R.RetrieveParams(method=method, k=10, m=20), inputs)
    out = Artefact.from_bytes(out.to_bytes())
    a = out.arrays
    assert set(RETRIEVED.arrays) <= set(a)
    k = len(a["cost"])
    assert 1 <= k <= 3 * 10 and all(len(a[n]) == k for n in ("log_index", "window", "weight", "query", "segment"))
    # per_query (default): K = 10 for each of the 3 sub-trajectories, unfilled slots go to the best of the rest
    assert (np.diff(a["cost"]) >= 0).all() or method == "random"  # best first
    assert ((a["weight"] >= W_MIN) & (a["weight"] <= W_MAX)).all()
    b = IndexView.of(index, inputs["parts"]).bounds[a["segment"]]
    assert ((a["window"][:, 0] >= b[:, 0]) & (a["window"][:, 1] <= b[:, 1])).all()  # inside the segment
    assert (a["window"][:, 1] > a["window"][:, 0]).all()
    assert a["query_window"].shape == (3, 2) and set(a["query"].tolist()) <= {0, 1, 2}
    assert out.meta["log_ids"] == index.meta["log_ids"] and out.meta["method"] == method


def test_without_per_query_k_is_for_the_whole_demo(setup):
    index, inputs = setup
    a = R.run(R.RetrieveParams(method="hand_no_vf", k=10, per_query=False), inputs).arrays
    assert len(a["cost"]) == 10 and (np.diff(a["cost"]) >= 0).all()
    b = R.run(R.RetrieveParams(method="hand_no_vf", k=10), inputs).arrays
    assert len(b["cost"]) > 10 and set(b["query"].tolist()) == {0, 1, 2}


def test_rerank_orders_by_visual_similarity_too(setup):
    index, inputs = setup
    plain = R.run(R.RetrieveParams(method="hand", k=5, m=20), inputs).arrays
    heavy = R.run(R.RetrieveParams(method="hand", k=5, m=20, rerank=1e6), inputs).arrays
    from pipeline.retrieval.index import IndexView
    from pipeline.retrieval.methods import Demo
    from pipeline.retrieval.visual import visual_cost

    view, demo = IndexView.of(index, inputs["parts"]), Demo.of(inputs["paths"], inputs["embed"])
    for q in range(3):
        a, b = demo.windows[q]
        vc = visual_cost(demo.emb[a], demo.emb[b - 1], view.emb_first, view.emb_last)
        segs = heavy["segment"][heavy["query"] == q]
        # with a huge rerank weight the kept windows of a query come in visual-cost order
        assert (np.diff(vc[segs]) >= -1e-9).all(), vc[segs]
    assert not np.array_equal(plain["segment"], heavy["segment"])  # the ranking did change


def test_first_weight_zero_uses_the_last_frame_only():
    from pipeline.retrieval.visual import visual_cost

    rng = np.random.default_rng(0)
    hf, hl, pf, pl = rng.normal(size=8), rng.normal(size=8), rng.normal(size=(5, 8)), rng.normal(size=(5, 8))
    np.testing.assert_allclose(visual_cost(hf, hl, pf, pl, 0.0), ((pl - hl) ** 2).sum(1))
    np.testing.assert_allclose(visual_cost(hf, hl, pf, pl, 0.5), 0.5 * ((pf - hf) ** 2).sum(1) + ((pl - hl) ** 2).sum(1))


def test_params_are_checked():
    with pytest.raises(ConfigError, match="method must be one of"):
        R.RetrieveParams(method="nope")
    with pytest.raises(ConfigError, match="rerank must be >= 0"):
        R.RetrieveParams(rerank=-1)
    with pytest.raises(ConfigError, match="first_weight must be >= 0"):
        R.RetrieveParams(first_weight=-0.5)
    with pytest.raises(ConfigError, match="m must be >= 1, got 0"):
        R.RetrieveParams(m=0)
    with pytest.raises(ConfigError, match="k must be >= 1"):
        R.RetrieveParams(k=-3)


def test_bad_inputs(setup):
    index, inputs = setup
    wide = Artefact("embedding", 1, {"emb": np.zeros((len(inputs["embed"].arrays["emb"]), 5), np.float32)}, {})
    for method in ("strap", "hand"):
        with pytest.raises(HandError, match="same \\[stages.embed\\] backend"):
            R.run(R.RetrieveParams(method=method), {**inputs, "embed": wide})
    with pytest.raises(HandError, match="ground truth"):
        R.run(R.RetrieveParams(method="oracle"), {**inputs, "gt_play": None})
    with pytest.raises(HandError, match="expected artefact index"):
        R.run(R.RetrieveParams(), {**inputs, "index": inputs["paths"]})


def test_a_demo_without_motion_is_an_error(setup):
    index, inputs = setup
    flat = Artefact("paths", 1, {"rel_xy": np.zeros((0, 2), np.float32), "offsets": np.zeros(4, np.int64),
                                 "bounds": np.array([[0, 1], [1, 2], [2, 3]])}, {})
    with pytest.raises(HandError, match="no play window matched"):
        R.run(R.RetrieveParams(), {**inputs, "paths": flat})
