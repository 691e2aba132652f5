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


def test_contact_frames_are_each_windows_lowest_image_point():
    from pipeline.retrieval.visual import contact_frames

    # y grows down the image: window 0 goes down 2 steps then up (lowest at its frame 2 = 10 + 2);
    # window 1 only goes up (its first frame is the lowest); window 2 has no steps; window 3 ties
    rel = np.array([[0, .1], [0, .2], [0, -.5], [0, -.1], [0, -.1], [0, .1], [0, -.1], [0, .1]], np.float32)
    offsets = np.array([0, 3, 5, 5, 8])
    starts = np.array([10, 13, 15, 15])
    assert contact_frames(rel, offsets, starts, skip=0.0).tolist() == [12, 13, 15, 16]  # a tie keeps the first
    # skip 0.5: only the second half counts (window 0, frames 10-13: from 12 on; window 1: from 14 on;
    # window 3, frames 15-18 at heights 0, .1, 0, .1: from 17 on, so its last frame)
    assert contact_frames(rel, offsets, starts, skip=0.5).tolist() == [12, 14, 15, 18]


def test_contact_term_ranks_the_segment_whose_contact_frame_matches(setup):
    """Two segments alike at their last frames but not at their contact frames: only the contact
    term tells them apart, and it prefers the one whose contact frame looks like the hand's."""
    from pipeline.retrieval.visual import visual_costs

    h_last, h_contact = np.array([[1.0, 0, 0]]), np.array([[0, 1.0, 0]])
    p_last = np.array([[1.0, 0, 0], [1.0, 0, 0]])
    p_contact = np.array([[0, 0, 1.0], [0, 1.0, 0]])  # segment 1 touched what the hand touched
    off = visual_costs(h_last, h_last, p_last, p_last, 0.0, [(0.0, h_contact, p_contact)])[0]
    on = visual_costs(h_last, h_last, p_last, p_last, 0.0, [(1.0, h_contact, p_contact)])[0]
    assert off[0] == off[1]  # control: without the term the two tie
    assert on[1] < on[0] and on[1] == pytest.approx(0.0) and on[0] == pytest.approx(2.0)

    index, inputs = setup  # through the stage: the index parts carry the contact frames' embeddings
    from pipeline.retrieval.methods import Demo

    view, demo = IndexView.of(index, inputs["parts"]), Demo.of(inputs["paths"], inputs["embed"])
    assert view.emb_contact is not None and view.emb_contact.shape == view.emb_last.shape
    base = R.run(R.RetrieveParams(method="hand", k=5, m=20, rerank=1e6), inputs).arrays
    heavy = R.run(R.RetrieveParams(method="hand", k=5, m=20, rerank=1e6, contact_weight=1e3), inputs).arrays
    for q in range(3):
        vc = visual_costs(demo.emb[demo.windows[q:q + 1, 0]], demo.emb[demo.windows[q:q + 1, 1] - 1],
                          view.emb_first, view.emb_last, 1.0, [(1e3, demo.emb[demo.contact[q:q + 1]], view.emb_contact)])[0]
        segs = heavy["segment"][heavy["query"] == q]
        assert (np.diff(vc[segs]) >= -1e-6).all(), vc[segs]  # kept in contact-weighted visual order
    assert not np.array_equal(base["segment"], heavy["segment"])  # control: the term changed the ranking


def test_contact_weight_on_an_index_without_contact_frames_says_how_to_fix(setup):
    index, inputs = setup
    old = {lid: Artefact(a.schema, 2, {k: v for k, v in a.arrays.items() if k != "emb_contact"}, a.meta)
           for lid, a in inputs["parts"].items()}  # parts written by index_part v2
    from pipeline.retrieval import index as IX

    IX.forget_open()
    try:
        with pytest.raises(HandError, match="index_part index"):
            R.run(R.RetrieveParams(method="hand", k=5, m=20, contact_weight=1.0), {**inputs, "parts": old})
        assert len(R.run(R.RetrieveParams(method="hand", k=5, m=20), {**inputs, "parts": old}).arrays["cost"])
    finally:
        IX.forget_open()
    with pytest.raises(ConfigError, match="contact_weight"):
        R.RetrieveParams(contact_weight=-1)
