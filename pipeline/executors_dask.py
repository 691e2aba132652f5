"""The Dask executor: each (stage, partition) task runs on a Dask distributed worker.

``hand run --executor dask --scheduler tcp://HOST:8786`` connects to a running cluster;
``--scheduler local`` starts a ``LocalCluster`` of ``run.jobs`` single-threaded worker processes.

What a task needs from a worker:
- the same code (the stage module named in the spec) and the raw log paths (a shared filesystem);
- the store URL: a folder all workers mount, or ``s3://bucket/prefix`` (see stores/s3.py);
- the stage's ``resources`` (e.g. ``{"GPU": 1}``), which become Dask worker resources: only workers
  started with ``--resources GPU=1`` take such a task. If no connected worker declares a resource a
  task needs, the constraint is dropped with a warning (the stage runs on CPU) unless
  ``HAND_DASK_STRICT_RESOURCES=1``, which keeps it (tasks wait for, e.g., an adaptive GPU worker).

A worker that dies mid-task loses nothing: the scheduler re-runs the task on another worker (up
to ``distributed.scheduler.allowed-failures`` times, then the task is reported failed). A re-run
is safe because objects are content-addressed and the record is written last (pipeline/task.py).
"""
from __future__ import annotations

import os
import time
import sys
import uuid
from typing import Any, Iterator

from pipeline.errors import ConfigError, MissingExtraError
from pipeline.executors import EXECUTORS, Result, for_worker
from pipeline.task import TaskSpec, execute


def _distributed():
    try:
        import distributed
    except ImportError:
        raise MissingExtraError("distributed", "dask", "the dask executor (--executor dask)") from None
    return distributed


def _declared(client) -> dict[str, float]:
    """Total of each resource over the workers now connected, e.g. {"GPU": 2.0}."""
    total: dict[str, float] = {}
    for w in client.scheduler_info(n_workers=-1)["workers"].values():
        for name, amount in (w.get("resources") or {}).items():
            total[name] = total.get(name, 0.0) + float(amount)
    return total


def _lost(store_url: str, spec: TaskSpec, error: str, kind: str) -> Result:
    """A task that never returned (its workers died): record the failure as execute() would."""
    from stores import open_store

    open_store(store_url).put_failure(spec.key, {
        "key": spec.key, "node": spec.node, "log": spec.log, "label": spec.label,
        "error": error, "type": kind, "traceback": "", "created_unix": time.time(),
    })
    return {"status": "failed", "error": error, "seconds": 0.0}


@EXECUTORS.register("dask")
class DaskExecutor:
    """Runs specs on a Dask cluster; ``scheduler`` is an address or "local" (a LocalCluster)."""

    def __init__(self, jobs: int = 2, scheduler: str = "local", client: Any = None,
                 worker_resources: dict[str, float] | None = None, connect_timeout_s: float = 30.0, **_: Any):
        self.jobs, self.scheduler, self.connect_timeout_s = jobs, scheduler, connect_timeout_s
        self.worker_resources = worker_resources  # LocalCluster only: resources each worker declares
        self._client, self._cluster, self._own_client = client, None, client is None
        self.strict = os.environ.get("HAND_DASK_STRICT_RESOURCES", "") not in ("", "0")
        self.warn = lambda msg: print(msg, file=sys.stderr)
        self._warned: set[tuple[str, str]] = set()  # (node, resource) already warned about
        self._running: dict[Any, tuple[str, TaskSpec]] = {}  # Dask future -> (store url, spec)
        self._declared: dict[str, float] = {}
        self._declared_at: float | None = None

    @property
    def client(self):
        if self._client is None:
            dd = _distributed()
            if self.scheduler == "local":
                # One thread per worker process: stages use numpy/torch threads of their own.
                self._cluster = dd.LocalCluster(n_workers=self.jobs, threads_per_worker=1, processes=True,
                                                dashboard_address=":0", resources=self.worker_resources)
                self._client = dd.Client(self._cluster)
                self.warn(f"dask: LocalCluster of {self.jobs} workers, dashboard {self._client.dashboard_link}")
            else:
                try:
                    self._client = dd.Client(self.scheduler, timeout=f"{self.connect_timeout_s}s")
                except (OSError, TimeoutError) as e:
                    raise ConfigError(
                        f"cannot reach the Dask scheduler at {self.scheduler!r} ({e}). Fix: start one "
                        f"(`dask scheduler`) and pass its tcp://HOST:PORT, or use --scheduler local") from None
        return self._client

    def _resources(self, spec: TaskSpec, declared: dict[str, float]) -> dict[str, float] | None:
        want = {k: float(v) for k, v in (spec.resources or {}).items() if v}
        missing = [k for k, v in want.items() if declared.get(k, 0.0) < v]
        if missing and not self.strict:
            if (spec.node, missing[0]) not in self._warned:
                self._warned.add((spec.node, missing[0]))
                self.warn(f"warning: no Dask worker declares {missing} for {spec.node}; running it on any "
                          f"worker. Fix: start workers with `dask worker ADDR --resources {missing[0]}=1`")
            want = {k: v for k, v in want.items() if k not in missing}
        return want or None

    slots = 1 << 30  # the Dask scheduler queues and orders by priority itself: submit every ready task

    def map(self, store_url: str, specs: list[TaskSpec]) -> Iterator[tuple[TaskSpec, Result]]:
        """Yield (spec, result) as tasks finish. A task that killed its workers comes back failed."""
        for s in specs:
            self.submit(store_url, s)
        while self._running:
            yield from self.wait()

    def submit(self, store_url: str, spec: TaskSpec, priority: int = 0) -> None:
        client = self.client
        now = time.monotonic()
        if self._declared_at is None or now - self._declared_at > 5.0:  # workers come and go (adaptive)
            self._declared, self._declared_at = _declared(client), now
        # fresh task keys: never reuse a result Dask still holds
        key = f"hand-{spec.node}-{spec.key[:16]}-{uuid.uuid4().hex[:8]}"
        # for_worker: a Dask worker draws no training step bars (it has no terminal of the runner's)
        fut = client.submit(execute, store_url, for_worker(spec), key=key, pure=False, priority=priority,
                            resources=self._resources(spec, self._declared))
        self._running[fut] = (store_url, spec)

    def wait(self) -> list[tuple[TaskSpec, Result]]:
        if not self._running:
            return []
        dd = _distributed()
        done, _ = dd.wait(list(self._running), return_when="FIRST_COMPLETED")
        out = []
        for fut in done:
            store_url, spec = self._running.pop(fut)
            try:
                res = fut.result()
            except dd.KilledWorker as e:
                res = _lost(store_url, spec, f"{e}. Fix: give workers more memory, or run `hand run "
                                             f"{spec.node} --executor local` to see the crash", "KilledWorker")
            except Exception as e:  # noqa: BLE001 - e.g. the stage module is missing on the worker
                res = _lost(store_url, spec, f"{type(e).__name__} on the Dask worker: {e}. Fix: install the "
                                             f"same code on every worker", type(e).__name__)
            fut.release()
            out.append((spec, res))
        return out

    def close(self) -> None:
        if self._client is not None and self._own_client:
            self._client.close()
        if self._cluster is not None:
            self._cluster.close()
        self._client = self._cluster = None
