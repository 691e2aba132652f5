"""The runner: cached stages do not run again, logs are known by content, quarantine, lineage."""
from __future__ import annotations

import io
import os
import shutil
import sys

from pipeline import toy_stages as toy
from pipeline.project import load_project
from pipeline.runner import DATASET, failed, run, status
from stores.local import LocalStore
from tests.conftest import snapshot, write_play


def _toy(tmp_path, monkeypatch, n=3, sets=()):
    play = tmp_path / "play"
    play.mkdir(exist_ok=True)
    for i in range(n):
        (play / f"log_{i}.mcap").write_bytes(f"log {i}\n".encode() * (i + 1))
    counter = tmp_path / "counter"
    monkeypatch.setenv("HAND_TOY_COUNTER", str(counter))
    cfg = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false",
                              "run.jobs=1", *sets])
    return LocalStore(tmp_path / "store"), cfg, play, counter


def _calls(counter) -> list[str]:
    return counter.read_text().split() if counter.exists() else []


def test_cached_stage_is_not_run_again(tmp_path, monkeypatch):
    st, cfg, play, counter = _toy(tmp_path, monkeypatch)
    plan = run(st, cfg, [], graph=toy.GRAPH, echo=lambda m: None)
    assert sorted(_calls(counter)) == ["toy_read"] * 3 + ["toy_sum"]
    assert {o.state for o in plan.out["read"].values()} == {"ran"}
    plan = run(st, cfg, [], graph=toy.GRAPH, echo=lambda m: None)  # nothing changed: nothing runs
    assert len(_calls(counter)) == 4
    assert {o.state for outs in plan.out.values() for o in outs.values()} == {"done"}
    (play / "log_9.mcap").write_bytes(b"new\n")  # a new log: one read, and the total again
    run(st, cfg, [], graph=toy.GRAPH, echo=lambda m: None)
    assert _calls(counter)[4:] == ["toy_read", "toy_sum"]


def test_params_change_reruns_and_status_says_stale(tmp_path, monkeypatch):
    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=2)
    run(st, cfg, ["read"], graph=toy.GRAPH, echo=lambda m: None)
    cfg2 = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false",
                               "run.jobs=1", "stages.toy_read.scale=2"])
    plan = status(st, cfg2, ["read"], graph=toy.GRAPH)
    assert {o.state for o in plan.out["read"].values()} == {"stale"}
    run(st, cfg2, ["read"], graph=toy.GRAPH, echo=lambda m: None)
    assert len(_calls(counter)) == 4
    assert {o.state for o in status(st, cfg2, ["read"], graph=toy.GRAPH).out["read"].values()} == {"done"}


def test_failure_quarantines_one_log(tmp_path, monkeypatch):
    st, cfg, play, counter = _toy(tmp_path, monkeypatch)
    (play / "log_bad.mcap").write_bytes(b"BAD log")
    msgs = []
    plan = run(st, cfg, [], graph=toy.GRAPH, echo=msgs.append)
    bad = failed(plan)
    assert len(bad) == 1 and "log_bad.mcap: file starts with BAD" in bad[0].error
    assert any(m.startswith("FAILED read log_bad.mcap@") for m in msgs)
    assert plan.out["total"][DATASET].state == "ran"  # the others still complete
    st_plan = status(st, cfg, [], graph=toy.GRAPH)
    assert sorted(o.state for o in st_plan.out["read"].values()) == ["done", "done", "done", "failed"]


def test_one_error_on_many_logs_is_printed_three_times_then_counted(tmp_path, monkeypatch):
    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=1)
    for i in range(7):
        (play / f"same_{i}.mcap").write_bytes(f"SAME {i}\n".encode())
    (play / "log_bad.mcap").write_bytes(b"BAD log")
    msgs = []
    plan = run(st, cfg, ["read"], graph=toy.GRAPH, echo=msgs.append)
    assert len(failed(plan)) == 8  # every part is still recorded as failed
    same = [m for m in msgs if m.startswith("FAILED read same_")]
    assert len(same) == 3 and all("SAME logs all fail alike" in m for m in same)
    assert any(m.startswith("FAILED read: 4 more parts with the same error (toy_read: SAME") for m in msgs)
    assert any(m.startswith("FAILED read log_bad.mcap@") for m in msgs)  # another error is printed on its own


def test_rename_move_touch_recompute_nothing(hand, capsys):
    logs = write_play(hand.play, 3)
    assert hand("run", "ingest") == 0
    before = snapshot(hand.store)
    logs[0].rename(hand.play / "renamed.mcap")
    (hand.play / "sub").mkdir()
    shutil.move(logs[1], hand.play / "sub" / logs[1].name)
    os.utime(logs[2], (1, 1))
    capsys.readouterr()
    assert hand("run", "ingest") == 0
    assert "ran" not in capsys.readouterr().out  # the runner prints a line only when it ran something
    assert snapshot(hand.store) == before
    assert {v["state"] for v in hand.status_json("ingest")["ingest"].values()} == {"done"}


def test_a_dying_worker_fails_only_its_log(tmp_path, monkeypatch):
    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=4)
    (play / "log_crash.mcap").write_bytes(b"CRASH now")
    cfg = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false",
                              "run.jobs=2"])
    plan = run(st, cfg, ["read"], graph=toy.GRAPH, echo=lambda m: None)
    # a task whose result was lost with the broken pool comes back as "cached" (done)
    states = sorted((o.state.replace("ran", "ok").replace("done", "ok"), o.label.split("@")[0])
                    for o in plan.out["read"].values())
    assert states == [("failed", "log_crash.mcap")] + [("ok", f"log_{i}.mcap") for i in range(4)]
    assert "worker process died" in failed(plan)[0].error
    st_plan = status(st, cfg, ["read"], graph=toy.GRAPH)
    assert sorted(o.state for o in st_plan.out["read"].values()) == ["done"] * 4 + ["failed"]


def test_pool_workers_see_the_environment_of_their_run(tmp_path, monkeypatch):
    """The forkserver keeps the environment it started with; each pool must still see the current one
    (this made the suite's outcome depend on test order)."""
    from pipeline.executors import LocalExecutor

    for i in range(2):  # the first pass starts the forkserver; the second changes the variable after it
        (tmp_path / f"r{i}").mkdir()
        st, cfg, play, counter = _toy(tmp_path / f"r{i}", monkeypatch, n=2)
        ex = LocalExecutor(jobs=2)
        try:
            run(st, cfg, ["read"], graph=toy.GRAPH, echo=lambda m: None, executor=ex)
        finally:
            ex.close()
        assert _calls(counter) == ["toy_read"] * 2


def test_independent_nodes_run_side_by_side(tmp_path, monkeypatch):
    """A long dataset task does not hold back the tasks of a later node that do not need it: here
    ``slow`` waits until a ``mark`` task (a node after it) has run, which node by node would never happen."""
    from dags.nodes import In, Node

    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=2)
    monkeypatch.setenv("HAND_TOY_MARK", str(tmp_path / "marked"))
    cfg = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false",
                              "run.jobs=2"])
    graph = toy.GRAPH + (
        Node("slow", "toy_tag", toy.M, "dataset", (In("parts", "read", "play"),), {"tag": "slow", "await_mark_s": 60.0}),
        Node("mark", "toy_tag", toy.M, "log", (In("part", "read"),), {"tag": "mark", "mark": True}),
    )
    msgs: list[str] = []
    plan = run(st, cfg, [], graph=graph, echo=msgs.append)
    assert not failed(plan), [o.error for o in failed(plan)]
    assert plan.out["slow"][DATASET].state == "ran"
    assert {o.state for o in plan.out["mark"].values()} == {"ran"}
    assert sorted(_calls(counter)) == ["mark", "mark", "slow", "toy_read", "toy_read", "toy_sum"]
    assert sorted(m.split()[0] for m in msgs) == ["mark", "read", "slow", "total"]  # a line per node that ran
    assert list(plan.out["read"]) == sorted(plan.out["read"])  # outcomes in partition order


def test_most_awaited_task_starts_first(tmp_path, monkeypatch):
    """With one worker, the per-log tasks that a dataset task waits on go before those nothing waits on,
    whatever their order in the graph; and a second run finds everything cached."""
    from dags.nodes import In, Node

    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=2)  # run.jobs = 1: inline, one at a time
    graph = (
        Node("leaf", "toy_tag", toy.M, "log", (In("raw", "raw"),), {"tag": "leaf"}),
        Node("feed", "toy_tag", toy.M, "log", (In("raw", "raw"),), {"tag": "feed"}),
        Node("sum", "toy_tag", toy.M, "dataset", (In("parts", "feed", "play"),), {"tag": "sum"}),
    )
    run(st, cfg, [], graph=graph, echo=lambda m: None)
    calls = _calls(counter)
    assert calls[:2] == ["feed", "feed"] and sorted(calls[2:]) == ["leaf", "leaf", "sum"]
    plan = run(st, cfg, [], graph=graph, echo=lambda m: None)
    assert len(_calls(counter)) == 5
    assert {o.state for outs in plan.out.values() for o in outs.values()} == {"done"}


def test_a_pool_that_broke_between_waits_still_runs_every_task(tmp_path, monkeypatch):
    """Tasks are submitted as they become ready, so a worker can die while others wait to be
    submitted: the broken pool refuses them, and they run one per fresh process instead."""
    import os
    from concurrent.futures.process import BrokenProcessPool

    import pytest

    from pipeline.executors import LocalExecutor

    st, cfg, play, counter = _toy(tmp_path, monkeypatch, n=3)
    ex = LocalExecutor(jobs=2)
    try:
        with pytest.raises(BrokenProcessPool):
            ex._get_pool().submit(os._exit, 3).result()  # a worker dies: the pool takes no more work
        plan = run(st, cfg, ["read"], graph=toy.GRAPH, echo=lambda m: None, executor=ex)
    finally:
        ex.close()
    assert {o.state for o in plan.out["read"].values()} == {"ran"} and not failed(plan)
    assert _calls(counter) == ["toy_read"] * 3


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_step_bars_reach_a_task_run_inline_on_a_terminal_only(tmp_path, monkeypatch):
    """[run] progress reaches a stage through its TaskContext (not the environment): on for a task the
    runner runs in its own process on a terminal, off in pool workers, off where progress = false."""
    from dags.nodes import In, Node
    from pipeline.executors import LocalExecutor

    graph = (Node("ctx", "toy_ctx", toy.M, "log", (In("raw", "raw"),)),)
    monkeypatch.setattr(sys, "stderr", _Terminal())
    for name, jobs, progress, want in (("inline", 1, "true", "True"), ("pool", 2, "true", "False"),
                                       ("quiet", 1, "false", "False")):
        (tmp_path / name).mkdir()
        st, cfg, play, counter = _toy(tmp_path / name, monkeypatch, n=2, sets=[f"run.progress={progress}"])
        ex = LocalExecutor(jobs=jobs)
        try:
            run(st, cfg, [], graph=graph, echo=lambda m: None, executor=ex)
        finally:
            ex.close()
        assert _calls(counter) == [f"progress={want}"] * 2, name
