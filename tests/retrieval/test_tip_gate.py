"""The touched-colour term's tip gate: a query keeps its tip part only where the play data has its tip colour."""
from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from pipeline.embedding.objects import N_HUE, merge_brightness
from pipeline.errors import ConfigError
from pipeline.retrieval import methods as M
from pipeline.retrieval.index import tip_parts
from pipeline.retrieval.settings import RetrievalSettings
from pipeline.retrieval.visual import sq_dists
from pipeline.stages.retrieve import RetrieveParams

D0 = 2 * N_HUE + 1
TW = 4.0  # the touch stage's tip_weight


def hist(bin_: int | None) -> np.ndarray:
    h = np.zeros(D0, np.float32)
    if bin_ is not None:
        h[bin_] = 1.0
    return h


def features(wide: int | None, tip: int | None) -> np.ndarray:
    """One sub-trajectory's touch features: the wide window, then sqrt(tip_weight) x the tip window."""
    return np.concatenate([hist(wide), np.float32(np.sqrt(TW)) * hist(tip)])


# play: 30 tips on the dark green bin (12), 30 on the button's bin (4), 20 with no colour
PLAY = np.stack([features(12, 12)] * 30 + [features(4, 4)] * 30 + [features(None, None)] * 20)


def test_a_query_keeps_its_tip_only_where_k_play_segments_share_its_colour():
    tips = lambda f: f[:, D0:]  # noqa: E731
    queries = np.stack([features(12, 13), features(36, 35), features(4, 4)])  # bright green, pink, button
    g = M.tip_gates(tips(queries), merge_brightness(tips(PLAY)), TW, k=25, gate=0.2)
    assert g.tolist() == [1.0, 0.0, 1.0]
    # bright green counts as green (a hue's two brightness levels are merged); unmerged, its 25th
    # nearest play tip is as far as two different colours
    raw = np.sort(sq_dists(tips(queries[:1]), tips(PLAY))[0])
    assert raw[24] == pytest.approx(2 * TW)
    # k counts segments: 30 share green, so asking for 40 finds it no more
    assert M.tip_gates(tips(queries), merge_brightness(tips(PLAY)), TW, k=40, gate=0.2).tolist() == [0.0, 0.0, 0.0]


def test_the_gate_drops_only_the_unmatched_querys_tip_term():
    queries = np.stack([features(36, 35), features(12, 12)])  # pink (unmatched), green (matched)
    demo = SimpleNamespace(touched=queries, tip_weight=TW)
    index = SimpleNamespace(touched=PLAY, touched_tips=tip_parts(PLAY))  # IndexView's two
    full = M.extra_terms(RetrievalSettings.of(RetrieveParams(touch_weight=8.0)), demo, index, [0, 1])
    gated = M.extra_terms(RetrievalSettings.of(RetrieveParams(touch_weight=8.0, tip_gate=0.2)), demo, index, [0, 1])
    cost = lambda terms: sum(np.asarray(w) * sq_dists(h, p) for w, h, p in terms)  # noqa: E731
    wide_only = 8.0 * sq_dists(queries[:, :D0], PLAY[:, :D0])
    assert np.allclose(cost(gated)[0], wide_only[0])  # pink: the wide window alone
    assert np.allclose(cost(gated)[1], cost(full)[1])  # green: as without the gate
    assert not np.allclose(cost(full)[0], wide_only[0])  # control: ungated, pink's tip term counts


def test_tip_gate_outside_0_1_is_rejected():
    with pytest.raises(ConfigError, match="tip_gate"):
        RetrieveParams(tip_gate=1.5)
