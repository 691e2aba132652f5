"""Two ways of ranking, tried on the affordances world's dev demos and off by default (they lift tap's
retrieval but not the policy, docs/findings/affordances.md): the query's tail matched on its own (a hand
demo's approach from rest says least about what the hand did), and the product of the S-DTW and visual
costs instead of their sum."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError
from pipeline.retrieval.methods import _rerank, query_tail
from pipeline.retrieval.settings import RetrievalSettings
from pipeline.stages import index as I
from pipeline.stages import retrieve as R
from schemas.artefact import Artefact

STEP = 0.02  # image units: the paths below are already resampled at the stage's resample_step
RIGHT, UP, DOWN = (STEP, 0.0), (0.0, -STEP), (0.0, STEP)  # image y grows down


def _steps(*runs: tuple[tuple[float, float], int]) -> np.ndarray:
    return np.array([d for d, n in runs for _ in range(n)], np.float32)  # (n, 2)


def _paths(segments: list[np.ndarray]) -> Artefact:
    """A log whose sub-trajectories are ``segments`` (each (n, 2) steps between n + 1 frames), back to back."""
    offsets = np.concatenate([[0], np.cumsum([len(s) for s in segments])])
    frames = np.concatenate([[0], np.cumsum([len(s) + 1 for s in segments])])
    return Artefact("paths", 1, {"rel_xy": np.concatenate(segments), "offsets": offsets,
                                 "bounds": np.stack([frames[:-1], frames[1:]], 1)}, {})


def _embed(n_frames: int) -> Artefact:
    return Artefact("embedding", 1, {"emb": np.random.default_rng(n_frames).normal(size=(n_frames, 8)).astype(np.float32)}, {})


def _log(segments):
    p = _paths(segments)
    return p, _embed(int(p.arrays["bounds"][-1, 1]))


def test_the_tail_starts_lead_steps_before_the_lowest_point_of_the_second_half():
    q = _steps((RIGHT, 10), (DOWN, 5), (UP, 5))  # lowest image point after step 14
    assert len(query_tail(q, 0)) == 20 - 14
    assert len(query_tail(q, 2)) == 20 - 12
    np.testing.assert_array_equal(query_tail(q, 2)[:3], _steps((DOWN, 3)))
    assert len(query_tail(q, 100)) == 20  # never before the first step
    # a start lower than the rest (an arm near the camera) is passed over: only the second half counts
    low_start = _steps((DOWN, 8), (UP, 8), (RIGHT, 4))
    assert len(query_tail(low_start, 0)) == 20 - 10  # the second half's lowest point: its first step
    assert len(query_tail(np.zeros((0, 2), np.float32), 2)) == 0


@pytest.fixture(scope="module")
def tap_or_push():
    """One play log holding a tap approached from below and a push approached as the hand approaches."""
    tap = _steps((UP, 10), (DOWN, 5), (UP, 5))
    push = _steps((RIGHT, 10), (DOWN, 2), (RIGHT, 5), (UP, 5))
    paths, embed = _log([tap, push])
    parts = {"play": I.run_part(I.IndexPartParams(), {"paths": paths, "embed": embed})}
    hand = _log([_steps((RIGHT, 10), (DOWN, 5), (UP, 5))])  # from rest, off to the side: then the tap
    return {"paths": hand[0], "embed": hand[1], "index": I.in_memory(parts), "parts": parts}


def _best_segment(inputs, **kw) -> int:
    out = R.run(R.RetrieveParams(method="hand_no_vf", k=2, **kw), inputs)
    return int(out.arrays["segment"][0])


def test_the_tail_ranks_what_the_hand_did_above_how_it_got_there(tap_or_push):
    # the whole query matches the push better: its approach is the hand's, and only 5 steps stray
    assert _best_segment(tap_or_push) == 1
    # the tail (down, then up) is the tap's; matched on its own beside the whole query, the tap wins
    assert _best_segment(tap_or_push, tail_weight=1.0) == 0
    assert _best_segment(tap_or_push, tail_weight=0.1) == 1  # a light tail does not outweigh the rest


def test_product_fusion_lets_a_visual_cost_far_below_the_rest_decide():
    dtw = [np.array([1.1, 1.4, 0.5])]  # one query, three filtered segments
    vis = [np.array([0.05, 1.0, 1.0])]  # segment 0 looks like the demo, the others do not
    segs, owner = [np.arange(3)], np.zeros(1, np.int64)
    summed = _rerank(dtw, owner, vis, segs, 0.35, "sum")[0]
    product = _rerank(dtw, owner, vis, segs, 0.35, "product")[0]
    assert int(np.argmin(summed)) == 2  # the sum: S-DTW's wider spread decides
    assert int(np.argmin(product)) == 0  # the product: a visual cost 20x below the rest counts
    assert (product > 0).all()  # costs stay positive: the stage's weights are exp(-C / mean C)
    np.testing.assert_allclose(product, dtw[0] / dtw[0].mean() * (vis[0] / vis[0].mean()) ** 0.35)


@pytest.mark.parametrize("kw, words", [({"fusion": "max"}, "fusion must be one of"),
                                       ({"tail_weight": -1.0}, "tail_weight must be >= 0"),
                                       ({"tail_lead": -1}, "tail_lead must be >= 0"),
                                       ({"tail_weight": 1.0, "resample_step": 0.0}, "needs resample_step > 0")])
def test_bad_settings_say_what_to_set(kw, words):
    with pytest.raises(ConfigError, match=words):
        RetrievalSettings.of(R.RetrieveParams(**kw))
