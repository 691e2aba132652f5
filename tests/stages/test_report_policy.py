import json

import numpy as np
import pytest

from pipeline.errors import ConfigError, StageError
from pipeline.stages import report_policy
from schemas.artefact import Artefact


def _ev(task, succ, subtasks=None, replica=0, method=None, first_seed=50_000):
    s = np.array(succ, bool)
    n = len(s)
    arrays = {"success": s, "progress": s.astype(np.float32) * 0.5 + 0.25,
              "seed": np.arange(first_seed + replica * n, first_seed + (replica + 1) * n),
              "diag/closest_xy_m": np.linspace(0.01, 0.05, n).astype(np.float32)}
    return Artefact("evaluation", 1, arrays, {"task": task, "trials": n, "subtasks": subtasks or {},
                                               "replica": replica, "method": method, "demo_log": "demo_" + task})


def test_report_tables_json_markdown_png():
    ins = {
        "evaluate_base": {"d1": _ev("press_button", [0, 0, 1, 0]), "d2": _ev("cook", [0, 0, 0, 0], {"slide_pot": 1})},
        "evaluate_hand": {"d1": _ev("press_button", [1, 1, 1, 0]), "d2": _ev("cook", [1, 0, 1, 0], {"slide_pot": 4})},
    }
    art = report_policy.run(report_policy.ReportPolicyParams(), ins)
    js = art.meta["json"]
    assert js["trials"] == {"base": {"press_button": 4, "cook": 4}, "hand": {"press_button": 4, "cook": 4}}
    assert js["success"] == {"base": {"press_button": 1, "cook": 0}, "hand": {"press_button": 3, "cook": 2}}
    assert js["subtasks"]["hand"] == {"slide_pot": 4} and js["progress"]["hand"]["press_button"] == 0.625
    assert js["ci95"]["hand"]["press_button"] == report_policy.wilson(3, 4)
    assert js["paired"]["hand-base"]["press_button"]["diff"] == 0.5
    assert js["closest_xy_m"]["hand"]["cook"] == pytest.approx(0.03, abs=1e-4)
    md = art.meta["markdown"]
    assert "| press_button | 1/4 (" in md and md.index("press_button") < md.index("| cook")
    assert "| **mean %** | 12 | 62 |" in md and "hand-base on all: +50 points" in md
    assert art.arrays["png"][:8].tobytes() == b"\x89PNG\r\n\x1a\n"
    Artefact.from_bytes(art.to_bytes())  # JSON-able meta


def test_wilson_matches_known_values():
    lo, hi = report_policy.wilson(8, 10)  # textbook: 0.490 - 0.943
    assert lo == pytest.approx(0.4902, abs=1e-3) and hi == pytest.approx(0.9433, abs=1e-3)
    assert report_policy.wilson(0, 30)[0] == 0.0 and report_policy.wilson(30, 30)[1] == 1.0
    assert report_policy.wilson(24, 30)[0] > report_policy.wilson(8, 10)[0]  # more trials, tighter


def test_paired_difference_pools_replicas_and_is_reproducible():
    rng = np.random.default_rng(0)
    ins = {"evaluate_hand": {}, "evaluate_strap": {}}
    for k in range(3):
        ins[f"evaluate_hand.s{k}"] = {"d": _ev("reach_green_block", rng.random(10) < 0.8, replica=k, method="hand")}
        ins[f"evaluate_strap.s{k}"] = {"d": _ev("reach_green_block", rng.random(10) < 0.2, replica=k, method="strap")}
    js1 = report_policy.run(report_policy.ReportPolicyParams(plot=False), ins).meta["json"]
    js2 = report_policy.run(report_policy.ReportPolicyParams(plot=False), ins).meta["json"]
    d = js1["paired"]["hand-strap"]["reach_green_block"]
    assert js1 == js2 and d["trials"] == 30 and d["seeds"] == 3
    assert d["ci95"][0] <= d["diff"] <= d["ci95"][1] and d["ci95"][0] > 0
    assert js1["trials"]["hand"]["reach_green_block"] == 30


def test_report_bad_inputs():
    with pytest.raises(StageError, match="no evaluations"):
        report_policy.run(report_policy.ReportPolicyParams(), {"evaluate_hand": {}})
    with pytest.raises(ConfigError, match="bootstrap"):
        report_policy.ReportPolicyParams(bootstrap=5)


def test_base_and_blind_rollouts_count_once_however_many_demos_ask_for_their_task():
    base = _ev("press_button", [0, 1, 0, 0])  # one demo_task evaluation serves all three demos
    hand = [_ev("press_button", s) for s in ([1, 1, 1, 0], [1, 1, 0, 0], [0, 0, 0, 0])]
    for i, h in enumerate(hand):
        h.meta["demo_log"] = f"demo{i}"
    ins = {"evaluate_base": {"d0": base, "d1": base, "d2": base},
           "evaluate_base.s1": {"d0": _ev("press_button", [1, 1, 1, 1], replica=1)},  # other trial seeds: counted
           "evaluate_hand": {f"d{i}": h for i, h in enumerate(hand)}}
    js = report_policy.tables(ins)
    assert js["trials"]["base"]["press_button"] == 8 and js["success"]["base"]["press_button"] == 5
    assert js["trials"]["hand"]["press_button"] == 12  # demo-specific: every demo counts
    pair = js["paired"]["hand-base"]["press_button"]
    assert pair["trials"] == 12 and pair["diff"] == pytest.approx(5 / 12 - 1 / 4, abs=1e-4)  # each demo vs the same base


def test_a_base_with_the_goal_cue_counts_once_per_colour_and_pairs_with_each_demos_own():
    def ev(succ, colour, method):
        e = _ev("close_microwave", succ, method=method)
        return Artefact(e.schema, e.version, e.arrays, {**e.meta, "goal_colour_bin": colour})

    base_36, base_35 = ev([1, 1, 1, 1], 36, "base"), ev([0, 0, 0, 0], 35, "base")
    ins = {"evaluate_base": {"d1": base_36, "d2": base_36, "d3": base_35},  # d1, d2 share one evaluation
           "evaluate_hand": {d: ev([1, 1, 1, 1], 36, "hand") for d in ("d1", "d2", "d3")}}
    js = report_policy.run(report_policy.ReportPolicyParams(plot=False), ins).meta["json"]
    assert js["trials"]["base"]["close_microwave"] == 8 and js["success"]["base"]["close_microwave"] == 4
    d = js["paired"]["hand-base"]["close_microwave"]  # d1, d2 against 36's rollouts (0), d3 against 35's (+1)
    assert d["trials"] == 12 and d["diff"] == pytest.approx(1 / 3, abs=1e-4)


def test_base_evaluations_of_one_colour_but_other_rollouts_each_count():
    """Cue v3: demos of one colour can locate different pieces of it (their anchors), so two base
    evaluations of one colour are two evaluations unless their bytes are the same."""
    def ev(succ):
        e = _ev("close_microwave", succ, method="base")
        return Artefact(e.schema, e.version, e.arrays, {**e.meta, "goal_colour_bin": 36})

    ins = {"evaluate_base": {"d1": ev([1, 1, 1, 1]), "d2": ev([0, 0, 0, 0]), "d3": ev([0, 0, 0, 0])},
           "evaluate_hand": {d: _ev("close_microwave", [1, 1, 1, 1], method="hand") for d in ("d1", "d2", "d3")}}
    js = report_policy.run(report_policy.ReportPolicyParams(plot=False), ins).meta["json"]
    assert js["trials"]["base"]["close_microwave"] == 8  # d2 and d3 are the same bytes: once
    d = js["paired"]["hand-base"]["close_microwave"]  # d1 against its own base (0), d2 and d3 against theirs (+1)
    assert d["trials"] == 12 and d["diff"] == pytest.approx(2 / 3, abs=1e-4)


def test_base_vote_gets_its_column_and_pairs_with_each_hand_trial_on_its_seeds():
    """Issue 26: evaluate.base_vote (labelled "base" by evaluate: policy = "base") is its own column,
    and hand-base_vote pairs each HAND replica with the base_vote of the same trial seeds and demo."""
    def ev(task, succ, method, replica=0, demo=None):
        e = _ev(task, succ, replica=replica, method=method)
        return Artefact(e.schema, e.version, e.arrays, {**e.meta, "demo_log": demo})

    ins = {"evaluate_base": {"d1": ev("press_button", [0, 0, 0, 0], "base")},
           "evaluate_base_vote": {"d1": ev("press_button", [1, 1, 0, 0], "base"),
                                  "d2": ev("reach_green_block", [1, 1, 1, 1], "base")},
           "evaluate_base_vote.s1": {"d1": ev("press_button", [1, 0, 0, 0], "base", replica=1)},
           "evaluate_hand": {"d1": ev("press_button", [1, 1, 1, 0], "hand", demo="d1"),
                             "d2": ev("reach_green_block", [1, 1, 1, 0], "hand", demo="d2")},
           "evaluate_hand.s1": {"d1": ev("press_button", [1, 1, 1, 1], "hand", replica=1, demo="d1")}}
    art = report_policy.run(report_policy.ReportPolicyParams(plot=False), ins)
    js, md = art.meta["json"], art.meta["markdown"]
    assert js["trials"]["base_vote"] == {"press_button": 8, "reach_green_block": 4}
    assert js["success"]["base_vote"] == {"press_button": 3, "reach_green_block": 4}
    assert js["success"]["base"] == {"press_button": 0}  # the demo's own colour: a column of its own
    d = js["paired"]["hand-base_vote"]
    assert d["press_button"]["trials"] == 8 and d["press_button"]["seeds"] == 2
    assert d["press_button"]["diff"] == pytest.approx((3 - 2 + 4 - 1) / 8)  # replica 0: 3 vs 2, replica 1: 4 vs 1
    assert d["reach_green_block"]["diff"] == -0.25 and d["all"]["trials"] == 12
    head = md.splitlines()[0]
    assert head.index("| base |") < head.index("base + HAND's voted cue") < head.index("| HAND |")
    assert "hand-base_vote on press_button: +50 points" in md
    assert "What the fine-tune adds over the voted cue" in md and "press_button +50, reach_green_block -25; pooled" in md
    assert report_policy.render(json.loads(json.dumps(js, sort_keys=True))) == md  # --from FILE.json: the same


def test_render_of_a_report_without_base_vote_says_nothing_of_it():
    ins = {"evaluate_base": {"d1": _ev("press_button", [0, 1, 0, 0])},
           "evaluate_hand": {"d1": _ev("press_button", [1, 1, 1, 0])}}
    md = report_policy.render(json.loads(json.dumps(report_policy.tables(ins), sort_keys=True)))
    assert "voted cue" not in md and "base_vote" not in md and "hand-base on all" in md


def test_demo_swap_confusion_from_the_rival_scores_and_a_grouped_pool():
    """Issue 26: evaluations scored with their group siblings (rival/<task>) give, per method, a row per
    demonstrated task of how many trials did each task of its group; paired differences also pool over
    the grouped tasks. Kitchen tasks (no rivals) stay out of both."""
    def ev(task, succ, rivals, method, demo):
        e = _ev(task, succ, method=method)
        arrays = {**e.arrays, **{f"rival/{k}": np.array(v, bool) for k, v in rivals.items()}}
        return Artefact(e.schema, e.version, arrays, {**e.meta, "demo_log": demo})

    ins = {"evaluate_hand": {"d1": ev("open_microwave", [1, 1, 1, 0], {"close_microwave": [0, 0, 0, 1]}, "hand", "d1"),
                             "d2": ev("close_microwave", [1, 1, 0, 0], {"open_microwave": [0, 0, 0, 0]}, "hand", "d2"),
                             "d3": ev("press_button", [1, 1, 1, 1], {}, "hand", "d3")},
           "evaluate_base_vote": {"d1": ev("open_microwave", [0, 0, 0, 0], {"close_microwave": [1, 1, 1, 1]}, "base", None),
                                  "d2": ev("close_microwave", [1, 1, 1, 1], {"open_microwave": [0, 0, 0, 0]}, "base", None),
                                  "d3": ev("press_button", [1, 1, 1, 1], {}, "base", None)}}
    js = report_policy.tables(ins, report_policy.ReportPolicyParams(plot=False))
    assert js["swap"]["hand"] == {"open_microwave": {"open_microwave": 3, "close_microwave": 1, "trials": 4},
                                  "close_microwave": {"close_microwave": 2, "open_microwave": 0, "trials": 4}}
    assert js["swap"]["base_vote"]["open_microwave"] == {"open_microwave": 0, "close_microwave": 4, "trials": 4}
    d = js["paired"]["hand-base_vote"]
    assert d["grouped"]["trials"] == 8 and d["grouped"]["diff"] == pytest.approx((3 - 0 + 2 - 4) / 8)
    assert d["all"]["trials"] == 12
    md = report_policy.markdown(js, *report_policy.columns(js))
    assert "Demo swap, close_microwave / open_microwave" in md and "| HAND | open_microwave | 25 | 75* | 4 |" in md
    assert "press_button" not in md.split("Demo swap")[1]  # no rivals: not in a group
    assert "pooled over the grouped tasks -" in md or "pooled over the grouped tasks +" in md
    assert report_policy.render(json.loads(json.dumps(js, sort_keys=True))) == md


def test_several_bases_pool_and_report_their_spread():
    """[run] bases: evaluations of base b are nodes *.b<b>; the table pools them, ``bases`` gives each
    base's rate, the spread and the largest gap to the pooled rate, and the Markdown lists them."""
    ins = {"evaluate_hand": {"d1": _ev("press_button", [1, 1, 1, 1])},
           "evaluate_hand.b1": {"d1": _ev("press_button", [1, 1, 0, 0], replica=1)},
           "evaluate_hand.b2": {"d1": _ev("press_button", [1, 0, 0, 0], replica=2)},
           "evaluate_base": {"d1": _ev("press_button", [0, 0, 0, 0])}}
    js = report_policy.tables(ins, report_policy.ReportPolicyParams(plot=False))
    assert js["success"]["hand"]["press_button"] == 7 and js["trials"]["hand"]["press_button"] == 12
    b = js["bases"]["hand"]["press_button"]
    assert b["rates"] == {"0": [4, 4], "1": [2, 4], "2": [1, 4]} and b["spread"] == 0.75
    assert b["worst_gap"] == pytest.approx(round(1 - 7 / 12, 4))
    assert "base" not in js["bases"]  # one base only: no spread to give
    md = report_policy.markdown(js, *report_policy.columns(js))
    assert "- HAND per base (% success, base 0/1/...): press_button 100/50/25 (spread 75)" in md
    assert report_policy.render(json.loads(json.dumps(js, sort_keys=True))) == md


def test_a_multi_step_task_reports_each_subtask_given_the_one_before_and_the_switch_times():
    """Issue 27: cook's chain: prefixes, conditional rates with intervals, and the sequencer's switch
    step against the detector's done step."""
    ev = _ev("cook", [0, 0, 0, 0], {"slide_pot": 4, "put_object_in_pot": 2, "put_lid_on_pot": 1, "turn_knob": 0})
    ev.arrays["diag/done_step/slide_pot"] = np.array([30, 40, 50, 60], np.float32)
    ev.arrays["diag/done_step/put_object_in_pot"] = np.array([70, 90, -1, -1], np.float32)
    ev.arrays["diag/done_step/put_lid_on_pot"] = np.array([120, -1, -1, -1], np.float32)
    ev.arrays["diag/done_step/turn_knob"] = np.full(4, -1, np.float32)
    ev.arrays["switch_step"] = np.array([[34, 80, -1], [44, 85, 100], [45, -1, -1], [-1, -1, -1]], np.int32)
    js = report_policy.tables({"evaluate_hand": {"d": ev}})
    c = js["chain"]["hand"]["cook"]
    assert c["subtasks"] == ["slide_pot", "put_object_in_pot", "put_lid_on_pot", "turn_knob"]
    assert c["prefix"] == [[4, 4], [2, 4], [1, 4], [0, 4]]
    assert c["given_previous"] == [[4, 4], [2, 4], [1, 2], [0, 1]]
    assert c["ci95"][2] == report_policy.wilson(1, 2)
    slide, pick, _ = c["switch"]
    assert slide == {"median_steps": 4.0, "both": 3, "early": 1, "never": 1}  # 45 < 50 is early
    assert pick == {"median_steps": 2.5, "both": 2, "early": 1, "never": 2}  # +10 and -5
    md = report_policy.markdown(js, ["hand"], ["cook"])
    assert "put_lid_on_pot 1/2 (" in md and "sequencer switch minus detector" in md
    short = report_policy.tables({"evaluate_hand": {"d": _ev("cook", [0, 0], {"slide_pot": 0, "put_object_in_pot": 0,
                                                                                "put_lid_on_pot": 0, "turn_knob": 0})}})
    assert "put_object_in_pot - (never reached)" in report_policy.markdown(short, ["hand"], ["cook"])
    plain = report_policy.tables({"evaluate_hand": {"d": _ev("reach", [1, 0])}})
    assert "chain" not in plain
