"""report_retrieval: precision@K counted by hand on a tiny ground truth, grouping, outputs."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError
from pipeline.stages import report_retrieval as RR
from schemas.artefact import Artefact


def _gt(ids, scene=None, task=None, prim=None):
    meta = {"labels": ["a", "b"], "scene": scene or {}}
    if task:
        meta["task"] = task
    arrays = {"task_id": np.asarray(ids, np.float32)[:, None]}
    if prim is not None:
        arrays["primitive_index"] = np.asarray(prim, np.float32)[:, None]
    return Artefact("groundtruth", 1, arrays, meta)


def _ret(windows, queries, qwin):
    k = len(windows)
    return Artefact("retrieved", 1, {
        "log_index": np.zeros(k, np.int32), "window": np.asarray(windows, np.int64),
        "cost": np.arange(k, dtype=np.float64), "weight": np.ones(k), "query": np.asarray(queries, np.int32),
        "query_window": np.asarray(qwin, np.int64), "segment": np.zeros(k, np.int64)},
        {"log_ids": ["p"], "method": "x", "task": None})


GT_PLAY = {"p": _gt([0] * 10 + [-1] * 5 + [1] * 25)}
GT_HAND = {
    "std": _gt([1] * 10, task="b"),
    "yaw30": _gt([1] * 10, {"camera_shift_deg": 30, "axis": "yaw"}),
    "ood": _gt([1] * 10, {"ood": True}),
    "cook": _gt([0] * 10 + [1] * 10, task="cook", prim=[0] * 10 + [1] * 10),  # subtask switch at frame 10
}
# [0,10) is "a"; [10,20) is idle then "b" -> "b" (idle frames do not vote); [15,40) is "b"
W3 = [[0, 10], [10, 20], [15, 40]]


def _inputs():
    hand = {"std": _ret(W3, [0, 0, 0], [[0, 10]]), "yaw30": _ret(W3[1:], [0, 0], [[0, 10]]),
            "ood": _ret(W3[:1], [0], [[0, 10]]),
            "cook": _ret([[0, 10], [15, 40], [15, 40]], [0, 0, 1], [[0, 10], [10, 20]])}
    strap = {lid: _ret([[0, 10]], [0], r.arrays["query_window"]) for lid, r in hand.items()}
    return {"retrieve_hand": hand, "retrieve_strap": strap, "gt_play": GT_PLAY, "gt_hand": GT_HAND}


def test_counts_groups_and_outputs():
    out = RR.run(RR.ReportRetrievalParams(k=25), _inputs())
    rep = out.meta["json"]
    assert rep["k"] == 25
    assert rep["precision"] == {"hand": {"b": 2, "cook": 2}, "strap": {"b": 0, "cook": 1}}
    assert rep["camera_shift"] == {"hand": {"yaw": {"30": 2}}, "strap": {"yaw": {"30": 0}}}
    assert rep["ood"] == {"hand": {"b": 0}, "strap": {"b": 0}}
    assert rep["camera_shift_by_task"]["hand"] == {"b": {"yaw": {"30": 2}}}
    assert rep["summary"] == {"hand": 2.0, "strap": 0.5}
    assert rep["goals"]["hand_x_strap"] == {"met": True, "reached": 4.0, "need": 3.0}
    assert rep["goals"]["hand_each_task"] == {"met": False, "reached": 2, "need": 22.0}
    assert rep["goals"]["hand_ood_each_task"]["reached"] == 0
    assert rep["hand_boundary_f1"]["cook"]["f1"] == 1.0  # query windows cut at 10, the true switch
    assert rep["goals"]["cook_hand_boundary_f1"]["met"] is True
    assert "| HAND | 2 | 2 | 2.0 |" in out.meta["markdown"]
    assert "MISSED (2, need 22.0)" in out.meta["markdown"]
    assert out.arrays["png"][:8].tobytes() == b"\x89PNG\r\n\x1a\n"
    Artefact.from_bytes(out.to_bytes())  # JSON-safe meta (no NaN)
    top1 = RR.run(RR.ReportRetrievalParams(k=1), _inputs()).meta["json"]
    assert top1["precision"]["hand"] == {"b": 0, "cook": 1}  # only the first row counts


def test_bad_params_and_inputs():
    with pytest.raises(ConfigError, match="k must be >= 1, got 0"):
        RR.ReportRetrievalParams(k=0)
    bad = _inputs()
    bad["retrieve_hand"]["std"] = GT_PLAY["p"]
    with pytest.raises(Exception, match="expected artefact retrieved"):
        RR.run(RR.ReportRetrievalParams(), bad)


def test_several_demo_seeds_give_mean_and_spread():
    inputs = _inputs()
    GT = dict(GT_HAND, std2=_gt([1] * 10, task="b"), cook2=_gt([0] * 10 + [1] * 10, task="cook", prim=[0] * 10 + [1] * 10))
    inputs["gt_hand"] = GT
    inputs["retrieve_hand"]["std2"] = _ret(W3[:1], [0], [[0, 10]])  # 0 relevant (the first demo: 2)
    inputs["retrieve_hand"]["cook2"] = _ret([[0, 10]], [0], [[0, 4], [4, 20]])  # cut at 4: misses the switch
    rep = RR.run(RR.ReportRetrievalParams(k=25), inputs).meta["json"]
    assert rep["precision"]["hand"]["b"] == 1  # mean of 2 and 0
    assert rep["spread"]["precision"]["hand"]["b"] == {"mean": 1.0, "std": 1.0, "min": 0.0, "max": 2.0, "n": 2}
    assert rep["spread"]["ood"]["hand"]["b"]["n"] == 1
    f = rep["hand_boundary_f1"]["cook"]
    assert f["per_demo"] == [1.0, 0.0] and f["tp_fp_fn"] == [1, 1, 1] and f["f1"] == 0.5
    assert "1 ± 1" in RR.run(RR.ReportRetrievalParams(k=25), inputs).meta["markdown"]


def test_grouped_tasks_are_scored_by_their_own_labels_and_listed_by_group():
    """Affordances-world demos (scene world): a tap_green_block play window is relevant for the tap demo,
    a pick_up_green_block one is not; the groups present are listed with a table and a goal. The same
    labels recorded in the kitchen (no world) give no groups: the kitchen report is unchanged."""
    labels = ["tap_green_block", "pick_up_green_block", "close_microwave"]

    def gt(ids, world=None, task=None):
        return Artefact("groundtruth", 1, {"task_id": np.asarray(ids, np.float32)[:, None]},
                        {"labels": labels, "scene": {"world": world} if world else {}, **({"task": task} if task else {})})

    play = {"p": gt([0] * 10 + [1] * 10 + [2] * 10)}  # [0,10) tap, [10,20) pick, [20,30) close
    wins = [[0, 10], [10, 20], [20, 30]]
    for world in ("affordances", None):
        hand = {"tap": gt([0] * 8, world, "tap_green_block"), "close": gt([2] * 8, world, "close_microwave")}
        ret = {lid: _ret(wins, [0, 0, 0], [[0, 8]]) for lid in hand}
        rep = RR.run(RR.ReportRetrievalParams(k=25), {"retrieve_hand": ret, "gt_play": play, "gt_hand": hand}).meta
        assert rep["json"]["precision"] == {"hand": {"close_microwave": 1, "tap_green_block": 1}}
        if world:
            assert rep["json"]["groups"] == {"microwave_door": ["close_microwave"], "green_block_lift": ["tap_green_block"]}
            assert rep["json"]["goals"]["hand_grouped_each_task"] == {"met": False, "reached": 1, "need": 20.0}
            # every task is grouped and nothing was probed: the kitchen's task, shift, OOD and cook goals are
            # not measured here, so they are left out rather than reported as missed
            assert set(rep["json"]["goals"]) == {"hand_grouped_each_task"}
            assert "MISSED (None" not in rep["markdown"]
            assert "| green_block_lift | tap_green_block | 1 |" in rep["markdown"]
            assert RR.render(Artefact.from_bytes(RR.REPORT.artefact({}, rep).to_bytes()).meta["json"]) == rep["markdown"]
        else:
            assert "groups" not in rep["json"] and "hand_grouped_each_task" not in rep["json"]["goals"]
            assert rep["json"]["goals"]["hand_each_task"]["reached"] == 1  # the kitchen: every task is a standard one
            assert "Task groups" not in rep["markdown"]
