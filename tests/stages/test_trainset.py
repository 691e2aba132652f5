"""trainset: what a fine-tune trains on is independent of play logs no window comes from."""
from __future__ import annotations

import numpy as np

from pipeline.stages import trainset
from schemas.artefact import Artefact


def _retrieved(log_ids, li, windows, segments, n_candidates):
    return Artefact("retrieved", 1, {
        "log_index": np.array(li, np.int32), "window": np.array(windows, np.int64),
        "cost": np.array([1.0, 2.0, 3.0]), "weight": np.array([100.0, 50.0, 0.01]),
        "query": np.zeros(3, np.int32), "query_window": np.array([[0, 9]], np.int64),
        "segment": np.array(segments, np.int64)},
        {"log_ids": log_ids, "method": "hand", "k": 3, "m": 10, "task": "t", "weights": "w", "n_candidates": n_candidates})


def test_an_unretrieved_new_log_leaves_the_trainset_byte_identical():
    a, b, c, new = "a" * 64, "b" * 64, "c" * 64, "0" * 64  # "0..." sorts first: every index shifts
    before = _retrieved([a, b, c], [2, 0, 2], [[5, 9], [1, 4], [0, 3]], [7, 1, 6], 12)
    after = _retrieved([new, a, b, c], [3, 1, 3], [[5, 9], [1, 4], [0, 3]], [9, 3, 8], 15)
    t0, t1 = (trainset.run(trainset.TrainsetParams(), {"retrieved": r}) for r in (before, after))
    assert t0.to_bytes() == t1.to_bytes()
    assert t0.meta["log_ids"] == [a, c]  # only the logs windows come from: b is not listed
    ids = [t0.meta["log_ids"][i] for i in t0.arrays["log_index"]]
    assert list(zip(ids, t0.arrays["window"].tolist(), t0.arrays["weight"].tolist())) == [
        (a, [1, 4], 50.0), (c, [0, 3], 0.01), (c, [5, 9], 100.0)]  # by log, then window
    moved = _retrieved([new, a, b, c], [3, 0, 3], [[5, 9], [1, 4], [0, 3]], [9, 0, 8], 15)  # a window from the new log
    assert trainset.run(trainset.TrainsetParams(), {"retrieved": moved}).to_bytes() != t0.to_bytes()


def test_bad_inputs_name_the_problem():
    import pytest

    from pipeline.errors import HandError, StageError

    a, b = "a" * 64, "b" * 64
    out_of_range = _retrieved([a, b], [0, 2, 1], [[5, 9], [1, 4], [0, 3]], [1, 2, 3], 5)  # log_index 2 of 2 logs
    with pytest.raises(StageError, match="window 1 is malformed.*log_index 2 of 2"):
        trainset.run(trainset.TrainsetParams(), {"retrieved": out_of_range})
    empty_window = _retrieved([a, b], [0, 1, 1], [[5, 9], [4, 4], [0, 3]], [1, 2, 3], 5)  # [4, 4) is empty
    with pytest.raises(StageError, match=r"window 1 is malformed.*\[4, 4\]"):
        trainset.run(trainset.TrainsetParams(), {"retrieved": empty_window})
    with pytest.raises(HandError, match="expected artefact retrieved"):  # not a retrieved set at all
        trainset.run(trainset.TrainsetParams(), {"retrieved": Artefact("segment", 1, {}, {})})


def test_recording_shows_every_window(tmp_path):
    from viz import record

    r = _retrieved(["a" * 64, "b" * 64], [1, 0, 1], [[5, 9], [1, 4], [0, 3]], [1, 2, 3], 5)
    t = trainset.run(trainset.TrainsetParams(), {"retrieved": r})
    rrd = record("trainset", trainset.TrainsetParams(), {"retrieved": r}, t, title="t", node="trainset.hand")
    (tmp_path / "t.rrd").write_bytes(rrd)
    from rerun.chunk import RrdReader

    paths = set(RrdReader(str(tmp_path / "t.rrd")).store().schema().entity_paths())
    assert {"/trainset.hand/weights", "/trainset.hand/summary"} <= paths, paths


def _segments(**bounds):
    return {lid: Artefact("segment", 1, {"bounds": np.array(b, np.int64)}, {"kind": "play"}) for lid, b in bounds.items()}


def test_span_segment_stretches_each_window_to_its_play_sub_trajectory_and_top_keeps_the_best():
    """[stages.trainset] span = "segment" (the affordances world): a window covers the whole play
    sub-trajectory that holds its middle frame; top = n keeps the n best-weighted windows."""
    import pytest

    from pipeline.errors import ConfigError, StageError

    a, c = "a" * 64, "c" * 64
    ret = _retrieved([a, c], [1, 0, 1], [[5, 9], [1, 4], [12, 14]], [0, 0, 1], 3)
    segs = _segments(**{a: [[0, 6], [6, 20]], c: [[0, 4], [4, 11], [11, 30]]})
    t = trainset.run(trainset.TrainsetParams(span="segment"), {"retrieved": ret, "segments": segs})
    got = [(t.meta["log_ids"][i], w) for i, w in zip(t.arrays["log_index"], t.arrays["window"].tolist())]
    # c [5, 9] (middle 7) -> [4, 11]; a [1, 4] (middle 2) -> [0, 6]; c [12, 14] -> [11, 30]
    assert got == [(a, [0, 6]), (c, [4, 11]), (c, [11, 30])]
    top = trainset.run(trainset.TrainsetParams(top=2), {"retrieved": ret})
    assert sorted(top.arrays["weight"].tolist()) == [50.0, 100.0] and len(top.arrays["window"]) == 2
    assert trainset.run(trainset.TrainsetParams(), {"retrieved": ret, "segments": segs}).to_bytes() == \
        trainset.run(trainset.TrainsetParams(), {"retrieved": ret}).to_bytes()  # the default reads no segment
    with pytest.raises(StageError, match="no `segments` input"):
        trainset.run(trainset.TrainsetParams(span="segment"), {"retrieved": ret})
    with pytest.raises(StageError, match="has no segment artefact"):
        trainset.run(trainset.TrainsetParams(span="segment"), {"retrieved": ret, "segments": _segments(**{a: [[0, 20]]})})
    with pytest.raises(ConfigError, match="top must be >= 0"):
        trainset.TrainsetParams(top=-1)
