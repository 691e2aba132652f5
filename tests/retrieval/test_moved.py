"""The moved term: two play windows with the same path and frames, told apart only by whether the
touched object stayed where it was (stage touch's ``moved``: a pick takes its block, a tap leaves it)."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import HandError
from pipeline.retrieval import synthetic as S
from pipeline.retrieval.settings import RetrievalSettings
from pipeline.stages import index as I
from pipeline.stages import retrieve as R
from schemas.artefact import Artefact
from schemas.layouts import TOUCH

D = 4  # touch histogram width (unused here: touch_weight = 0)


def _touch(moved: np.ndarray) -> Artefact:
    n = len(moved)
    return TOUCH.artefact({"hist": np.zeros((n, D), np.float32), "contact": np.zeros(n, np.int64),
                           "xy_px": np.zeros((n, 2), np.float32), "moved": np.asarray(moved, np.float32)},
                          {"tip_weight": 0.0})


@pytest.fixture(scope="module")
def twins():
    """Two identical play logs; in 'taken' segment 5's object moved (1.0), in 'left' it stayed (0.0)."""
    paths, embed = S.play_log(np.random.default_rng(0), 30)[:2]
    n = len(paths.arrays["bounds"])
    moved = {"taken": np.zeros(n), "left": np.zeros(n)}
    moved["taken"][5] = 1.0
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": paths, "embed": embed, "touch": _touch(m)})
             for lid, m in moved.items()}
    s = 5
    a, b = paths.arrays["bounds"][s]
    o0, o1 = paths.arrays["offsets"][s:s + 2]
    demo = {"paths": Artefact("paths", 1, {"rel_xy": paths.arrays["rel_xy"][o0:o1], "offsets": np.array([0, o1 - o0]),
                                           "bounds": np.array([[0, b - a]])}, {}),
            "embed": Artefact("embedding", 1, {"emb": embed.arrays["emb"][a:b]}, {})}
    return parts, demo


def _first_log(params, parts, demo, moved: float) -> str:
    out = R.run(params, {**demo, "touch": _touch(np.array([moved])), "index": I.in_memory(parts), "parts": parts})
    return out.meta["log_ids"][out.arrays["log_index"][0]]


def test_the_demo_gets_the_window_whose_object_did_what_the_hands_did(twins):
    parts, demo = twins
    p = R.RetrieveParams(k=2, moved_weight=100.0, rerank=0.35)
    assert _first_log(p, parts, demo, moved=0.9) == "taken"  # the hand took the object: the pick
    assert _first_log(p, parts, demo, moved=0.0) == "left"  # the hand left it: the tap
    # control: without the term the twins tie and the order is the index's (sorted log ids)
    off = R.RetrieveParams(k=2, rerank=0.35)
    assert _first_log(off, parts, demo, moved=0.9) == _first_log(off, parts, demo, moved=0.0) == "left"


def test_the_term_needs_moved_on_both_sides_and_says_how_to_get_it(twins):
    parts, demo = twins
    old = {lid: I.run_part(I.IndexPartParams(), {"paths": demo["paths"], "embed": demo["embed"]}) for lid in ("a",)}
    with pytest.raises(HandError, match="moved_weight = 0"):
        R.run(R.RetrieveParams(k=1, moved_weight=1.0),
              {**demo, "touch": _touch(np.array([0.5])), "index": I.in_memory(old), "parts": old})
    from pipeline.retrieval.index import IndexInputError
    one = _touch(np.zeros(1))
    short = TOUCH.artefact({**one.arrays, "moved": np.zeros(2, np.float32)}, one.meta)  # 2 readings, 1 sub-trajectory
    with pytest.raises(IndexInputError, match="moved \\(2,\\) for 1 segments.*Fix: re-run touch"):
        R.run(R.RetrieveParams(k=1, moved_weight=1.0), {**demo, "touch": short, "index": I.in_memory(parts), "parts": parts})
    with pytest.raises(Exception, match="moved_weight must be >= 0"):
        RetrievalSettings.of(R.RetrieveParams(moved_weight=-1.0))
