"""The Dask executor: same results as the local pool, survives a killed worker, routes GPU stages."""
from __future__ import annotations

import os
import signal
import threading
import time

import pytest

from pipeline import toy_stages
from pipeline.executors import LocalExecutor, make_executor
from pipeline.executors_dask import DaskExecutor
from pipeline.runner import failed, run
from pipeline.task import TaskSpec
from stores import open_store
from tests.distributed import dist_stages
from tests.distributed.conftest import outputs, toy_cfg, write_logs
from tests.waits import wait_for

QUIET = lambda m: None  # noqa: E731
STALE_S = 400  # s3 lease staleness in the kill test, far above its normal run time


def _kill_busy_worker(client) -> str:
    """SIGKILL a worker process that is executing a task right now; return its address."""
    def busy():
        n = client.run(lambda dask_worker: len(dask_worker.state.executing))
        return next((a for a, k in n.items() if k), None)

    addr = wait_for(busy, "a worker executing a task")
    os.kill(client.run(os.getpid, workers=[addr])[addr], signal.SIGKILL)
    return addr


class KillOneWorker:
    """Wraps an executor: while every worker is held mid-task (toy_read waits on the gate file),
    kill one of them, then open the gate. The killed task has certainly not written its record."""

    def __init__(self, inner: DaskExecutor, started, gate, n_workers: int):
        self.inner, self.started, self.gate, self.n = inner, started, gate, n_workers
        self.killed, self.error, self.armed = None, None, True

    def _kill_then_open(self):
        try:
            wait_for(lambda: self.started() >= self.n, f"{self.n} tasks to start")
            self.killed = _kill_busy_worker(self.inner.client)
        except BaseException as e:  # noqa: BLE001 - reported by the test
            self.error = e
        finally:
            self.gate.touch()

    def map(self, store_url, specs):
        it = self.inner.map(store_url, specs)
        self.inner.client  # noqa: B018 - start the cluster here, not in the thread
        if self.armed:  # the runner maps once per node: kill during the first (gated) node only
            self.armed = False
            threading.Thread(target=self._kill_then_open, daemon=True).start()
        yield from it

    def close(self):
        self.inner.close()


@pytest.mark.parametrize("backend", ["local", "s3"])
def test_killed_worker_loses_nothing(backend, tmp_path, monkeypatch, request):
    """A LocalCluster of 2 workers; one dies mid-task; the store equals a clean local run's.

    On S3 the dead worker leaves its run-key lease behind: the retry must take it over at once
    (a dead process on this host), not wait for it to go stale."""
    counter, gate = tmp_path / "counter.txt", tmp_path / "gate"
    monkeypatch.setenv("HAND_TOY_COUNTER", str(counter))
    monkeypatch.setenv("HAND_TOY_GATE", str(gate))
    # A lease goes stale only after this long: finishing sooner shows the dead holder's lease was
    # taken over at once (it names a dead pid on this host), not waited out.
    monkeypatch.setenv("HAND_S3_LOCK_STALE_S", str(STALE_S))
    write_logs(tmp_path / "play", 4)
    cfg = toy_cfg(tmp_path / "play")
    url = str(tmp_path / "dask") if backend == "local" else request.getfixturevalue("s3_url")
    starts = lambda: counter.read_text().splitlines().count("toy_read") if counter.exists() else 0  # noqa: E731
    ex = KillOneWorker(make_executor("dask", jobs=2, scheduler="local"), starts, gate, n_workers=2)
    t0 = time.monotonic()
    try:
        plan = run(open_store(url), cfg, [], executor=ex, echo=QUIET, graph=toy_stages.GRAPH)
    finally:
        ex.close()
    assert ex.error is None and ex.killed and not failed(plan)
    assert time.monotonic() - t0 < STALE_S, "the retry waited for the dead worker's lease to go stale"
    monkeypatch.delenv("HAND_TOY_GATE")
    assert starts() >= 5, f"the killed task should have started twice, toy_read ran {starts()}x"
    clean = run(open_store(str(tmp_path / "clean")), cfg, [], executor=LocalExecutor(jobs=2), echo=QUIET,
                graph=toy_stages.GRAPH)
    assert outputs(plan) == outputs(clean) and all(outputs(plan).values())
    st = open_store(url)
    assert st.verify() == [] and st.gc(dry_run=True) == []
    assert len(list(st.iter_records())) == 5
    if backend == "s3":
        assert list(st._list("locks")) == []  # the dead holder's lease was taken over and released


def test_gpu_stage_runs_only_on_gpu_worker(gpu_cluster, tmp_path):
    cluster, client = gpu_cluster
    write_logs(tmp_path / "play", 6)
    pids = client.run(os.getpid)
    names = {a: w["name"] for a, w in client.scheduler_info(n_workers=-1)["workers"].items()}
    gpu_pid = next(pids[a] for a, n in names.items() if n == "gpu")
    ex = make_executor("dask", jobs=2, scheduler=cluster.scheduler_address)
    try:
        plan = run(open_store(str(tmp_path / "st")), toy_cfg(tmp_path / "play"), [], executor=ex, echo=QUIET,
                   graph=dist_stages.GRAPH)
    finally:
        ex.close()
    assert not failed(plan)
    st = open_store(str(tmp_path / "st"))
    recs = [r for _, r in st.iter_records()]
    gpu_recs = [r for r in recs if r["stage"] == "toy_gpu"]
    assert len(gpu_recs) == 6 and {r["pid"] for r in gpu_recs} == {gpu_pid}
    assert {r["pid"] for r in recs} <= set(pids.values())


def test_spec_resources_follow_params(tmp_path):
    from pipeline.runner import Plan

    write_logs(tmp_path / "play", 1)
    for gain, want in ((2, {"GPU": 1}), (1, {})):
        plan = Plan(open_store(str(tmp_path / "st")), toy_cfg(tmp_path / "play", **{"toy_gpu.gain": gain}), [],
                    dist_stages.GRAPH)
        node = plan.nodes[1]
        plan.out["read"] = {p: plan.spec(plan.nodes[0], p)[1] for p in plan.parts(plan.nodes[0])}
        for oc in plan.out["read"].values():
            oc.output = "0" * 64
        spec, _ = plan.spec(node, plan.parts(node)[0])
        assert spec.resources == want


def _spec(node: str, resources: dict) -> TaskSpec:
    return TaskSpec(key="0" * 64, node=node, stage=node, module="", params={}, inputs={}, input_ids={}, log=None,
                    label="dataset", resources=resources)


def test_missing_resource_falls_back_or_waits(monkeypatch):
    spec = _spec("embed", {"GPU": 1})
    ex = DaskExecutor(client=object())
    warned = []
    ex.warn = warned.append
    assert ex._resources(spec, {"GPU": 1.0}) == {"GPU": 1.0}
    assert ex._resources(spec, {}) is None and "--resources GPU=1" in warned[0]
    assert ex._resources(spec, {}) is None and len(warned) == 1  # once per node, not per log
    assert ex._resources(_spec("ingest", {}), {}) is None
    monkeypatch.setenv("HAND_DASK_STRICT_RESOURCES", "1")
    assert DaskExecutor(client=object())._resources(spec, {}) == {"GPU": 1.0}


def test_runner_on_s3_with_dask_workers(gpu_cluster, s3_url, tmp_path):
    """Workers in other processes share one s3:// store; the result equals a local-store run."""
    cluster, _ = gpu_cluster
    write_logs(tmp_path / "play", 4)
    cfg = toy_cfg(tmp_path / "play")
    ex = make_executor("dask", scheduler=cluster.scheduler_address)
    try:
        plan = run(open_store(s3_url), cfg, [], executor=ex, echo=QUIET, graph=dist_stages.GRAPH)
    finally:
        ex.close()
    local = run(open_store(str(tmp_path / "st")), cfg, [], executor=LocalExecutor(jobs=1), echo=QUIET,
                graph=dist_stages.GRAPH)
    assert not failed(plan) and outputs(plan) == outputs(local)
    assert open_store(s3_url).verify() == []


def test_unreachable_scheduler_says_how_to_fix():
    from pipeline.errors import ConfigError

    with pytest.raises(ConfigError, match="dask scheduler"):
        DaskExecutor(scheduler="tcp://127.0.0.1:9", connect_timeout_s=1).client  # noqa: B018


def test_cli_run_real_ingest_on_dask(gpu_cluster, tmp_path):
    """`hand run ingest --executor dask --scheduler ADDR` on synthetic MCAPs == the local pool."""
    from pipeline.cli.main import main
    from pipeline.logs.synthetic import write_dataset

    cluster, client = gpu_cluster
    logs = write_dataset(tmp_path / "raw", n_play=3, n_hand=1, n_frames=12, width=32, height=32)
    flags = ["run", "ingest", "--play", str(tmp_path / "raw/play"), "--hand", str(tmp_path / "raw/hand"), "--no-viz"]
    assert main(["--store", str(tmp_path / "dask"), *flags, "--executor", "dask",
                 "--scheduler", cluster.scheduler_address]) == 0
    assert main(["--store", str(tmp_path / "local"), *flags, "-j", "1"]) == 0
    dask_st, local_st = open_store(str(tmp_path / "dask")), open_store(str(tmp_path / "local"))
    recs = [r for _, r in dask_st.iter_records()]
    assert len(recs) == 4 and {r["pid"] for r in recs} <= set(client.run(os.getpid).values())
    for r in recs:
        assert local_st.get_record(r["key"])["objects"]["output"] == r["objects"]["output"]
    assert len(logs["play"]) == 3


def test_task_that_keeps_killing_workers_is_quarantined(tmp_path, monkeypatch):
    """After allowed-failures deaths the task is reported failed and recorded; other logs finish."""
    import dask

    (tmp_path / "marks").mkdir()
    monkeypatch.setenv("HAND_CRASH_MARKS", str(tmp_path / "marks"))  # the crash waits for the 2 good logs
    monkeypatch.setenv("HAND_CRASH_AFTER", "2")
    write_logs(tmp_path / "play", 2)
    (tmp_path / "play" / "crash.mcap").write_bytes(b"CRASH")
    with dask.config.set({"distributed.scheduler.allowed-failures": 1}):
        ex = make_executor("dask", jobs=2, scheduler="local")
        try:
            plan = run(open_store(str(tmp_path / "st")), toy_cfg(tmp_path / "play"), [], executor=ex, echo=QUIET,
                       graph=dist_stages.CRASH_GRAPH)
        finally:
            ex.close()
    bad = failed(plan)
    assert [o.label.split("@")[0] for o in bad] == ["crash.mcap"] and "died" in bad[0].error
    good = [o for o in plan.out["crash"].values() if o.state != "failed"]
    # "done" too: a result held by a worker that then died is recomputed, and finds its record
    assert len(good) == 2 and all(o.state in ("ran", "done") and o.output for o in good)
    assert open_store(str(tmp_path / "st")).get_failure(bad[0].key)["type"] == "KilledWorker"


def test_dask_workers_draw_no_step_bars():
    """A task sent to a Dask worker runs away from the runner's terminal: its spec goes without
    progress, the rest of it unchanged."""
    import dataclasses

    sent = []

    class Client:
        def scheduler_info(self, n_workers=-1):
            return {"workers": {}}

        def submit(self, fn, store_url, spec, **kw):
            sent.append(spec)
            return object()

    spec = dataclasses.replace(_spec("pretrain", {}), progress=True)
    DaskExecutor(client=Client()).submit("file:///tmp/none", spec)
    assert sent == [dataclasses.replace(spec, progress=False)]
