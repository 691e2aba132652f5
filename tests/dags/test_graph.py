"""The graph is consistent: every node's stage is registered, inputs name earlier nodes, and
node param overrides are valid params of their stage."""
from __future__ import annotations

import sys

from dags.graph import GRAPH, closure, load_stage, nodes
from pipeline.config import build


def test_every_node_loads_and_overrides_are_valid():
    names = nodes()
    assert len(names) == len(GRAPH)
    for node in GRAPH:
        stage = load_stage(node)
        assert stage.name == node.stage
        build(stage.params, node.params, node.name)  # raises on an unknown override key


def test_closure_is_topological_and_includes_ancestors():
    order = [n.name for n in closure(["paths"])]
    assert order == ["ingest", "point", "track", "segment", "paths"]
    assert {"index", "pretrain", "retrieve.hand"} <= {n.name for n in closure(["finetune.hand"])}


def test_stage_modules_do_not_import_torch_at_import_time():
    """`make` with nothing to do must stay fast: torch is imported inside run() only."""
    import subprocess

    code = ("import sys\nfrom dags.graph import GRAPH, load_stage\n[load_stage(n) for n in GRAPH]\n"
            "heavy=[m for m in ('torch','mujoco','transformers','dask','dagster','rerun') if m in sys.modules]\n"
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"stage modules import heavy packages at import time: {out.stdout}"


def test_policy_seeds_add_paired_replicas_for_hand_strap_base_and_blind():
    from dags.graph import graph_for

    assert graph_for(1) is GRAPH
    g = nodes(graph_for(3))  # consistent: inputs name earlier nodes, no duplicates
    for node in g.values():
        build(load_stage(node).params, node.params, node.name)
    assert g["finetune.hand.s2"].params == {"seed": 2} and "finetune.no_vf.s1" not in g
    for m in ("hand", "strap", "base", "blind"):
        assert g[f"evaluate.{m}.s1"].params.get("replica") == 1 and "replica" not in g[f"evaluate.{m}"].params
    assert [i.node for i in g["evaluate.blind"].inputs] == ["demo_task"]  # blind never sees a policy, nor the demo
    # the base reads the demo's goal cue only (its touched colour): one run per (task, colour), not per demo
    assert [i.node for i in g["evaluate.base"].inputs] == ["pretrain", "demo_task", "goal"]
    assert [i.node for i in nodes(graph_for(3, goal=False))["evaluate.base"].inputs] == ["pretrain", "demo_task"]
    report_inputs = {i.node for i in g["report_policy"].inputs}
    assert {f"evaluate.{m}.s{k}" for m in ("hand", "strap", "base", "blind") for k in (1, 2)} <= report_inputs
    assert {n for n in g if n.startswith("evaluate.")} == report_inputs


def test_run_methods_pick_the_policies_a_run_builds():
    import pytest

    from dags.graph import graph_for
    from pipeline.errors import ConfigError
    from pipeline.project import load_project
    from pipeline.runner import graph_of

    g = nodes(graph_of(load_project(None, ["run.methods=['hand', 'strap']"])))
    assert {n for n in g if n.startswith(("finetune.", "evaluate."))} == {
        "finetune.hand", "finetune.strap", "evaluate.hand", "evaluate.strap", "evaluate.base", "evaluate.blind",
        "evaluate.base_vote"}
    assert {i.node for i in g["report_policy"].inputs} == {n for n in g if n.startswith("evaluate.")}
    assert "finetune.scratch" in nodes(graph_for(1, methods=()))  # empty: every method
    with pytest.raises(ConfigError, match="unknown \\['hnad'\\]"):
        load_project(None, ["run.methods=['hnad']"])
    with pytest.raises(ConfigError, match="must include 'hand'"):
        load_project(None, ["run.methods=['strap']"])


def test_base_vote_is_the_base_with_hands_voted_cue_on_each_of_hands_trial_seeds():
    """Issue 26: evaluate.base_vote{.sK} = the base, no adapter, reading goal_vote.hand, with the replica
    (trial seeds) of evaluate.hand{.sK}; only where HAND is built and the base reads a cue."""
    from dags.graph import graph_for

    g = nodes(graph_for(3))
    for k, t in enumerate(("", ".s1", ".s2")):
        bv, hand = g[f"evaluate.base_vote{t}"], g[f"evaluate.hand{t}"]
        assert [(i.name, i.node) for i in bv.inputs] == [("base", "pretrain"), ("demo", "demo_task"),
                                                        ("goal", "goal_vote.hand")]
        assert bv.params == {"policy": "base", **({"replica": k} if k else {})}
        assert bv.params.get("replica") == hand.params.get("replica")
        assert f"evaluate.base_vote{t}" in {i.node for i in g["report_policy"].inputs}
    assert "evaluate.base_vote.s3" not in g and "evaluate.base_vote" in nodes(GRAPH)
    assert not any(n.startswith("evaluate.base_vote") for n in nodes(graph_for(3, goal=False)))  # no cue, no vote
    assert not any(n.startswith("evaluate.base_vote") for n in nodes(graph_for(1, methods=("strap",))))



def test_bases_repeat_pretraining_and_everything_on_it_with_their_own_trial_seeds():
    """[run] bases = 3: pretrain.b1/.b2 (seeds 1, 2), their tokens, fine-tunes and evaluations, on
    replicas b * seeds + k; base 0 keeps the one-base graph's node names and params."""
    from dags.graph import graph_for

    one, three = nodes(graph_for(2, methods=("hand",))), nodes(graph_for(2, methods=("hand",), bases=3))
    assert set(one) < set(three)
    for name, n in one.items():
        if name != "report_policy":
            assert three[name] == n, name  # base 0: the same node, so the same run keys
    assert three["pretrain.b2"].params == {"seed": 2} and "pretrain.b3" not in three
    ft = three["finetune.hand.s1.b2"]
    assert {i.node for i in ft.inputs} >= {"pretrain.b2", "tokens.b2"} and ft.params == {"seed": 1}
    assert three["evaluate.hand.s1.b2"].params == {"replica": 5}  # b * seeds + k = 2 * 2 + 1
    assert three["evaluate.base_vote.b1"].params == {"policy": "base", "replica": 2}
    assert {i.node for i in three["evaluate.base_vote.b1"].inputs} == {"pretrain.b1", "demo_task", "goal_vote.hand"}
    assert three["evaluate.blind.b1"].params == {"policy": "blind", "replica": 2}
    reps = [n.params.get("replica", 0) for k, n in three.items() if k.startswith("evaluate.hand")]
    assert sorted(reps) == list(range(6))  # every HAND evaluation on trial seeds of its own
    assert len(three["report_policy"].inputs) == 3 * len(one["report_policy"].inputs)


def test_a_method_without_pretrained_weights_is_not_repeated_on_other_bases():
    """HAND without pretraining trains the whole policy; on base b >= 1 it would train the same model
    again (same config, normaliser, data and seed), so it stays on base 0 while the adapters repeat."""
    from dags.graph import BASE_FREE_METHODS, graph_for

    assert BASE_FREE_METHODS == ("scratch",)
    three = nodes(graph_for(1, bases=3))
    assert "finetune.scratch" in three and "evaluate.scratch" in three
    assert not [n for n in three if n.startswith(("finetune.scratch.", "evaluate.scratch."))]
    for m in ("hand", "no_vf", "uniform", "strap"):
        assert {f"finetune.{m}.b1", f"evaluate.{m}.b2"} <= set(three), m
    assert "evaluate_scratch" in {i.name for i in three["report_policy"].inputs}


def test_trainsets_read_the_play_segments_only_when_they_stretch_windows():
    """[stages.trainset] span = "segment" adds the listed play logs' segment edge to every trainset;
    with the default span the trainsets read their retrieval alone (no segment I/O per demo)."""
    from dags.graph import graph_for
    from pipeline.project import ProjectConfig
    from pipeline.runner import graph_of

    plain, stretched = nodes(graph_for(1)), nodes(graph_for(1, segments=True))
    for name in ("trainset.hand", "trainset.strap"):
        assert [i.node for i in plain[name].inputs] == [plain[name].inputs[0].node]
        seg = [i for i in stretched[name].inputs if i.node == "segment"]
        assert len(seg) == 1 and (seg[0].scope, seg[0].by) == ("listed", "retrieved")
    assert graph_of(ProjectConfig()) is graph_for(1)
    on = ProjectConfig(stages={"trainset": {"span": "segment"}})
    assert any(i.node == "segment" for i in nodes(graph_of(on))["trainset.hand"].inputs)
