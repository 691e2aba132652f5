"""Executors run task specs (see pipeline/task.py). The runner does not care where.

``local`` (default): a process pool of ``run.jobs`` workers, or inline for a single task.
Others (``dask``) register themselves here from their own module.
"""
from __future__ import annotations

import multiprocessing as mp
import os
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Protocol

from pipeline.registry import Registry
from pipeline.task import TaskSpec, execute

Result = dict[str, Any]


class Executor(Protocol):
    def map(self, store_url: str, specs: list[TaskSpec]) -> Iterator[tuple[TaskSpec, Result]]:
        """Yield (spec, result) as tasks finish, in any order."""

    def close(self) -> None: ...


EXECUTORS: Registry[Callable[..., Executor]] = Registry("executor")


def _pool(n: int) -> ProcessPoolExecutor:
    """``n`` forkserver workers that see this process's environment as it is now. (The forkserver is
    started once and keeps the environment of that moment; variables set later would not reach it.)"""
    # forkserver: workers never inherit torch/OpenMP threads from the parent.
    return ProcessPoolExecutor(n, mp_context=mp.get_context("forkserver"), initializer=_set_env,
                               initargs=(dict(os.environ),))


def _set_env(env: dict[str, str]) -> None:
    os.environ.clear()
    os.environ.update(env)
    # Pool workers run side by side, so their training step bars would overwrite each other; the
    # runner's per-node task bar shows their progress instead (a task run inline keeps its bar).
    os.environ.pop("HAND_PROGRESS", None)


@EXECUTORS.register("local")
class LocalExecutor:
    def __init__(self, jobs: int = 2, **_: Any):
        self.jobs = jobs
        self._pool: ProcessPoolExecutor | None = None

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = _pool(self.jobs)
        return self._pool

    def map(self, store_url: str, specs: list[TaskSpec]) -> Iterator[tuple[TaskSpec, Result]]:
        if self.jobs == 1 or len(specs) == 1:
            for s in specs:
                yield s, execute(store_url, s)
            return
        pool = self._get_pool()
        futs = {pool.submit(execute, store_url, s): s for s in specs}
        left: list[TaskSpec] = []
        for f in as_completed(futs):
            try:
                yield futs[f], f.result()
            except BrokenProcessPool:  # a worker died (OOM kill, native crash): every pending task fails
                left.append(futs[f])
        if left:  # run the rest one per fresh process, so only the culprit fails and the others complete
            self._pool.shutdown(wait=False, cancel_futures=True)
            self._pool = None
            for s in left:
                with _pool(1) as solo:
                    try:
                        yield s, solo.submit(execute, store_url, s).result()
                    except BrokenProcessPool as e:
                        yield s, {"status": "failed", "seconds": 0.0, "error": f"the worker process died while "
                                  f"running {s.node} on {s.label} ({e}); Fix: check memory (dmesg) and the log"}

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def make_executor(name: str, **kwargs: Any) -> Executor:
    if name not in EXECUTORS:
        try:
            __import__(f"pipeline.executors_{name}")
        except ImportError:
            pass
    return EXECUTORS.get(name)(**kwargs)
