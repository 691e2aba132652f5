"""demo_task: demos of one task give identical bytes, so base and blind evaluate once per task."""
from __future__ import annotations

import pytest

from pipeline.errors import StageError
from pipeline.runner import failed, run
from pipeline.stages import demo_task
from schemas.artefact import Artefact
from stores.local import LocalStore
from tests.schemas.world import make_world


def _episode(task, log_id, n_subtasks=1):
    import numpy as np

    return Artefact("episode", 1, {"t_ns": np.arange(3, dtype=np.int64)},
                    {"task": task, "n_subtasks": n_subtasks, "log_id": log_id, "kind": "hand"})


def test_demos_of_one_task_give_the_same_bytes_and_other_tasks_do_not():
    run = lambda ep: demo_task.run(demo_task.DemoTaskParams(), {"episode": ep}).to_bytes()  # noqa: E731
    assert run(_episode("press_button", "a" * 64)) == run(_episode("press_button", "b" * 64))
    assert run(_episode("press_button", "a" * 64)) != run(_episode("cook", "a" * 64))
    with pytest.raises(StageError, match="has no task.*Fix: record the demo with its task name"):
        run(_episode(None, "c" * 64))


def _once(plan, node):
    outs = list(plan.out[node].values())
    assert len(outs) == 2 and sorted(o.state for o in outs) == ["done", "ran"], node  # computed once
    assert outs[0].output == outs[1].output and outs[0].key == outs[1].key


def test_base_and_blind_run_once_for_two_demos_of_one_task(tmp_path):
    # without the goal cue the base sees nothing of the demo but its task
    cfg, _, _ = make_world(tmp_path, n_hand=2, extra=["stages.pretrain.goal='none'"])  # two demos of reach_block
    store = LocalStore(tmp_path / "store")
    plan = run(store, cfg, ["evaluate.base", "evaluate.blind", "evaluate.hand"], echo=lambda m: None)
    assert failed(plan) == []
    _once(plan, "evaluate.base")
    _once(plan, "evaluate.blind")
    hand = list(plan.out["evaluate.hand"].values())
    assert [o.state for o in hand] == ["ran", "ran"] and hand[0].output != hand[1].output  # each demo its own


def test_a_base_with_the_goal_cue_runs_once_per_demo_colour(tmp_path):
    from pipeline.runner import status

    cfg, _, _ = make_world(tmp_path, n_hand=2)  # the default base reads the demo's touched colour
    store = LocalStore(tmp_path / "store")
    plan = run(store, cfg, ["evaluate.base", "evaluate.blind", "evaluate.hand", "evaluate.scratch"], echo=lambda m: None)
    assert failed(plan) == []  # adapters on cached tokens and from scratch on frames both get the cue
    _once(plan, "evaluate.blind")
    goals = status(store, cfg, ["goal"]).out["goal"]
    demos = list(plan.out["evaluate.base"])
    same_goal = goals[demos[0]].output == goals[demos[1]].output
    base = [plan.out["evaluate.base"][d] for d in demos]
    assert (base[0].key == base[1].key) == same_goal  # the goal, not the log, decides
    ev = Artefact.from_bytes(store.get(base[0].output))
    goal = Artefact.from_bytes(store.get(goals[demos[0]].output))
    assert ev.meta["goal_colour_bin"] == goal.meta["colour_bin"]  # the base: the demo's own colour
    votes = status(store, cfg, ["goal_vote.hand"]).out["goal_vote.hand"]
    for d in demos:  # HAND's adapters: the colour its retrieval's play segments voted for
        hand = Artefact.from_bytes(store.get(plan.out["evaluate.hand"][d].output))
        assert hand.meta["goal_colour_bin"] == Artefact.from_bytes(store.get(votes[d].output)).meta["colour_bin"]


def test_recording_names_the_task(tmp_path):
    from rerun.chunk import RrdReader

    from viz import journey_id, record

    ep = _episode("press_button", "d" * 64, n_subtasks=2)
    out = demo_task.run(demo_task.DemoTaskParams(), {"episode": ep})
    rrd = record("demo_task", demo_task.DemoTaskParams(), {"episode": ep}, out, title="t", node="demo_task",
                 log_id="d" * 64)
    (tmp_path / "t.rrd").write_bytes(rrd)
    (entry,) = RrdReader(str(tmp_path / "t.rrd")).recordings()
    assert entry.recording_id == journey_id("d" * 64)  # joins the demo's journey
    assert "/demo_task/summary" in set(RrdReader(str(tmp_path / "t.rrd")).store().schema().entity_paths())
