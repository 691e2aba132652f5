"""Executors run task specs (see pipeline/task.py). The runner does not care where.

``local`` (default): a process pool of ``run.jobs`` workers, or inline for a single task.
Others (``dask``) register themselves here from their own module.

Two ways to drive one: ``map(specs)`` runs a batch; ``submit(spec)`` then ``wait()`` lets the runner
start each task as soon as its inputs exist (pipeline/taskgraph.py), with ``slots`` tasks at a time.
An executor with only ``map`` still works: the runner then hands it each batch of ready tasks.
"""
from __future__ import annotations

import dataclasses
import multiprocessing as mp
import os
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from concurrent.futures.process import BrokenProcessPool
from typing import Any, Callable, Iterator, Protocol

from pipeline.registry import Registry
from pipeline.task import TaskSpec, execute

Result = dict[str, Any]


class Executor(Protocol):
    def map(self, store_url: str, specs: list[TaskSpec]) -> Iterator[tuple[TaskSpec, Result]]:
        """Yield (spec, result) as tasks finish, in any order."""

    def close(self) -> None: ...


class StreamingExecutor(Executor, Protocol):
    slots: int  # how many submitted tasks the runner keeps unfinished at once

    def submit(self, store_url: str, spec: TaskSpec, priority: int = 0) -> None:
        """Start one task (higher ``priority`` first, where the executor queues)."""

    def wait(self) -> list[tuple[TaskSpec, Result]]:
        """Block until at least one submitted task has finished; return every one that has."""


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


def for_worker(spec: TaskSpec) -> TaskSpec:
    """``spec`` for a worker process: no training step bars. Pool workers run side by side, so their
    bars would overwrite each other; the runner's per-node task bar shows their progress instead (a
    task run inline keeps its bar)."""
    return dataclasses.replace(spec, progress=False) if spec.progress else spec


@EXECUTORS.register("local")
class LocalExecutor:
    """A pool of ``jobs`` worker processes. A task that would run alone (nothing else submitted or
    running) runs inline in this process instead, as every task does with ``jobs`` = 1."""

    def __init__(self, jobs: int = 2, **_: Any):
        self.jobs = self.slots = jobs
        self._pool: ProcessPoolExecutor | None = None
        self._queued: list[tuple[str, TaskSpec]] = []  # submitted, not started yet
        self._running: dict[Any, tuple[str, TaskSpec]] = {}  # pool future -> (store url, spec)

    def _get_pool(self) -> ProcessPoolExecutor:
        if self._pool is None:
            self._pool = _pool(self.jobs)
        return self._pool

    def map(self, store_url: str, specs: list[TaskSpec]) -> Iterator[tuple[TaskSpec, Result]]:
        for s in specs:
            self.submit(store_url, s)
        while self._queued or self._running:
            yield from self.wait()

    def submit(self, store_url: str, spec: TaskSpec, priority: int = 0) -> None:
        self._queued.append((store_url, spec))  # started by wait(): inline if it is alone then

    def wait(self) -> list[tuple[TaskSpec, Result]]:
        if not (self._queued or self._running):
            return []
        if self.jobs == 1 or (len(self._queued) == 1 and not self._running):
            url, s = self._queued.pop(0)
            return [(s, execute(url, s))]
        pool, refused = self._get_pool(), []
        for url, s in self._queued:
            try:
                self._running[pool.submit(execute, url, for_worker(s))] = (url, s)
            except BrokenProcessPool:  # a worker died since the last wait: the pool takes no more
                refused.append((url, s))
        self._queued.clear()
        if refused:
            return self._rerun_solo([], refused)
        done, _ = wait_futures(list(self._running), return_when=FIRST_COMPLETED)
        out, lost = self._collect(done)
        return out + self._rerun_solo(lost, []) if lost else out

    def _rerun_solo(self, lost: list, refused: list) -> list[tuple[TaskSpec, Result]]:
        """A worker died (OOM kill, native crash): the pool is broken and every task still in it fails
        with it. Collect the ones that finished, then run the rest one per fresh process, so that only
        the culprit fails."""
        out, lost_too = self._collect(wait_futures(list(self._running)).done)
        self._pool.shutdown(wait=False, cancel_futures=True)
        self._pool = None
        return out + [(s, _solo(url, s)) for url, s in lost + lost_too + refused]

    def _collect(self, done) -> tuple[list[tuple[TaskSpec, Result]], list[tuple[str, TaskSpec]]]:
        out, lost = [], []
        for f in done:
            url, s = self._running.pop(f)
            try:
                out.append((s, f.result()))
            except BrokenProcessPool:
                lost.append((url, s))
        return out, lost

    def close(self) -> None:
        if self._pool is not None:
            self._pool.shutdown()
            self._pool = None


def _solo(store_url: str, spec: TaskSpec) -> Result:
    """Run one task in a fresh process of its own: its crash fails it alone."""
    with _pool(1) as solo:
        try:
            return solo.submit(execute, store_url, for_worker(spec)).result()
        except BrokenProcessPool as e:
            return {"status": "failed", "seconds": 0.0, "error": f"the worker process died while running "
                    f"{spec.node} on {spec.label} ({e}); Fix: check memory (dmesg) and the log"}


def make_executor(name: str, **kwargs: Any) -> Executor:
    if name not in EXECUTORS:
        try:
            __import__(f"pipeline.executors_{name}")
        except ImportError:
            pass
    return EXECUTORS.get(name)(**kwargs)
