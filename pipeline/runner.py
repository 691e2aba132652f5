"""The runner: walks the graph from dags/, skips up-to-date (stage, log) pairs, runs the rest.

It plans one task per (node, partition: a log, or the whole dataset), computes its run key --
sha256 of canonical JSON over (stage name, stage version, params, input content ids) -- once the
tasks it reads have ended, and hands the tasks whose record is missing to the executor; tasks of
different nodes run side by side where they do not depend on each other (pipeline/taskgraph.py).
A failed task quarantines its log: downstream tasks of that log are skipped, every other log
still completes, and the run exits non-zero.
"""
from __future__ import annotations

import heapq
import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dags.graph import closure, graph_for, load_stage
from dags.nodes import PER_ROLES, Node
from pipeline.config import build, to_dict
from pipeline.params import from_stages, key_params
from pipeline.project import ProjectConfig
from pipeline import playset
from pipeline.rawlogs import HashCache, check_folders, collect
from pipeline.stage import RawLog
from pipeline.task import TaskSpec
from pipeline.taskgraph import TaskGraph
from schemas.artefact import Artefact, canonical_json
from stores.base import Store, sha256_hex

DATASET = "dataset"  # partition id of whole-dataset nodes


def run_key(stage: str, version: int, params: dict[str, Any], input_ids: dict[str, Any]) -> str:
    """The cache key of one run. Pinned by a test: changing this invalidates every store."""
    return sha256_hex(canonical_json({"stage": stage, "version": version, "params": params, "inputs": input_ids}).encode())


SHOWN_FAILURES = 3  # a node's failures with one error printed in full; the rest are counted


@dataclass
class Outcome:
    """What happened to one (node, partition)."""

    node: str
    part: str  # log id or "dataset"
    label: str
    state: str  # done | ran | failed | blocked | pending | stale
    key: str | None = None
    output: str | None = None
    error: str | None = None
    raw: list[str] = field(default_factory=list)


def graph_of(cfg: ProjectConfig):
    """The project's graph: its fine-tune seeds, bases and policy methods, the goal cue's edges where its
    base reads one, and the trainsets' segment edges where they stretch windows to play sub-trajectories."""
    from pipeline.stages.pretrain import PretrainParams
    from pipeline.stages.trainset import TrainsetParams

    goal = cfg.stage_params("pretrain").get("goal", PretrainParams.goal) != "none"
    segments = cfg.stage_params("trainset").get("span", TrainsetParams.span) == "segment"
    return graph_for(cfg.run.policy_seeds, goal, cfg.run.methods, cfg.run.bases, segments)


class Plan:
    """Logs by role, and for every planned (node, part) its outcome so far."""

    def __init__(self, store: Store, cfg: ProjectConfig, targets: list[str], graph=None):
        self.store, self.cfg = store, cfg
        self.nodes = closure(targets, graph or graph_of(cfg))
        folders = {r: [cfg.resolve(p) for p in getattr(cfg.dataset, r)] for r in ("play", "demo", "probe")}
        check_folders({"play": folders["play"]})  # hand-demo folders may not exist yet
        state_dir = Path(getattr(store, "root", Path(".hand"))) / "state"
        self.logs: dict[str, list[RawLog]] = collect(folders, HashCache(state_dir / "rawhash.json"))
        self.by_id = {lg.log_id: lg for logs in self.logs.values() for lg in logs}
        self.out: dict[str, dict[str, Outcome]] = {}
        self._params: dict[str, dict[str, Any]] = {}
        self._key_params: dict[str, dict[str, Any]] = {}
        # weights folders are known by content, cached by (path, size, mtime) like the raw logs
        self._weights = HashCache(state_dir / "weighthash.json")
        self._listed: dict[str, list[str]] = {}  # artefact id -> the log ids its meta lists
        self.playset: dict[str, Any] | None = playset.current(store)  # what `pretrain` reads (scope "playset")

    def take_first_playset(self) -> None:
        """No snapshot yet (or an empty one): snapshot the play logs found now (the first run)."""
        if not (self.playset and self.playset["log_ids"]):
            self.playset, _ = playset.advance(self.store, [lg.log_id for lg in self.logs.get("play", [])])

    def playset_ids(self) -> list[str]:
        if self.playset is None:  # status before any run: what the first run would snapshot
            return sorted(lg.log_id for lg in self.logs.get("play", []))
        return list(self.playset["log_ids"])

    def listed(self, oid: str) -> list[str]:
        if oid not in self._listed:
            self._listed[oid] = sorted(Artefact.from_bytes(self.store.get(oid), f"object {oid}").meta["log_ids"])
        return self._listed[oid]

    def parts(self, node: Node) -> list[str]:
        if node.per == "dataset":
            return [DATASET]
        return sorted(lg.log_id for r in PER_ROLES[node.per] for lg in self.logs.get(r, []))

    def label(self, part: str) -> str:
        if part == DATASET:
            return DATASET
        lg = self.by_id[part]
        return f"{lg.path.name}@{part[:8]}"

    def params(self, node: Node) -> dict[str, Any]:
        """The node's validated params as plain JSON (computed once per node, not per log)."""
        if node.name not in self._params:
            stage = load_stage(node)
            merged = from_stages(stage.params, {**self.cfg.stage_params(stage.name), **node.params},
                                 self.cfg.stage_params, f"stages.{stage.name}")
            self._params[node.name] = to_dict(build(stage.params, merged, f"stages.{stage.name}"))
        return self._params[node.name]

    def key_params(self, node: Node) -> dict[str, Any]:
        """What of the params the run key covers: shared + selected backend's fields, weights by sha256."""
        if node.name not in self._key_params:
            self._key_params[node.name] = key_params(load_stage(node).params, self.params(node), self._weights.log_id)
            self._weights.save()
        return self._key_params[node.name]

    def spec(self, node: Node, part: str) -> tuple[TaskSpec | None, Outcome]:
        """Task spec for (node, part), or None with the reason it cannot run yet."""
        stage = load_stage(node)
        label = self.label(part)
        inputs: dict[str, Any] = {}
        input_ids: dict[str, Any] = {}
        raw: set[str] = set()
        for inp in node.inputs:
            if inp.node == "raw":
                lg = self.by_id[part]
                if lg.error:  # an unreadable folder entry: failed before it runs, in `run` and `status` alike
                    return None, Outcome(node.name, part, label, "failed", error=lg.error)
                inputs[inp.name] = {"scope": "raw", "value": {"path": str(lg.path), "log_id": lg.log_id,
                                                             "kind": lg.kind, "role": lg.role}}
                input_ids[inp.name] = lg.log_id
                raw.add(lg.log_id)
                continue
            up = self.out.get(inp.node, {})
            if inp.scope in ("same", "one"):
                o = up.get(part if inp.scope == "same" else DATASET)
                if o is None or o.output is None:
                    why = f"waiting on {inp.node}" + (f" ({o.state})" if o else "")
                    return None, Outcome(node.name, part, label, "blocked", error=why)
                inputs[inp.name] = {"scope": inp.scope, "value": o.output, **({} if inp.load else {"load": False})}
                input_ids[inp.name] = o.output
                raw.update(o.raw)
                continue
            if inp.scope == "playset":  # the snapshot's logs that have an output (as scope "play")
                scope, ids = "play", [lid for lid in self.playset_ids() if lid in up and up[lid].output]
            elif inp.scope == "listed":  # exactly the logs another input names: every one must be there
                scope, ids = "play", self.listed(inputs[inp.by]["value"])
                missing = [lid for lid in ids if lid not in up or not up[lid].output]
                if missing:
                    why = (f"input {inp.by!r} names {len(missing)} log(s) with no {inp.node} output "
                           f"({', '.join(m[:8] for m in missing[:3])}). Fix: re-run those logs' stages")
                    return None, Outcome(node.name, part, label, "blocked", error=why)
            else:  # every log of the scope's roles that has an output
                roles = PER_ROLES[inp.scope]
                every = sorted(lg.log_id for r in roles for lg in self.logs.get(r, []))
                scope, ids = inp.scope, [lid for lid in every if lid in up and up[lid].output]
            pairs = [[lid, up[lid].output] for lid in ids]
            inputs[inp.name] = {"scope": scope, "value": pairs, **({} if inp.load else {"load": False})}
            input_ids[inp.name] = pairs
            for lid in ids:
                raw.update(up[lid].raw)
        params = self.params(node)
        key = run_key(stage.name, stage.version, self.key_params(node), input_ids)
        spec = TaskSpec(
            key=key, node=node.name, stage=stage.name, module=node.module, params=params, inputs=inputs,
            input_ids=input_ids, log=None if part == DATASET else part, label=label, raw=sorted(raw),
            viz=self.cfg.run.viz, progress=step_bars(self.cfg),
            # a mapping, or a function of the params (e.g. a GPU only for a model backend)
            resources=dict(stage.resources(params) if callable(stage.resources) else stage.resources),
        )
        return spec, Outcome(node.name, part, label, "pending", key=key, raw=sorted(raw))


def step_bars(cfg: ProjectConfig) -> bool:
    """Whether training loops draw step bars: ``[run] progress`` and stderr is a terminal (never in
    logs or CI). Executors clear it for tasks they run in other processes (pipeline/executors.py)."""
    return bool(cfg.run.progress) and sys.stderr.isatty()


def run(store: Store, cfg: ProjectConfig, targets: list[str], executor=None, echo=print, graph=None) -> Plan:
    """Bring ``targets`` (default: everything) up to date. Returns the plan with outcomes."""
    from pipeline.executors import make_executor

    plan = Plan(store, cfg, targets, graph)
    if any(i.scope == "playset" for n in plan.nodes for i in n.inputs):
        plan.take_first_playset()
    own = executor is None
    executor = executor or make_executor(cfg.run.executor, jobs=cfg.run.jobs, scheduler=cfg.run.scheduler)
    try:
        _Run(plan, store, executor, echo, cfg.run.progress).go()
    finally:
        if own:
            executor.close()
    return plan


class _Run:
    """One run: start each task once every task it reads has ended (pipeline/taskgraph.py), the
    most-awaited first; a node's summary line is printed when its last task ends."""

    def __init__(self, plan: Plan, store: Store, executor, echo, progress: bool):
        self.plan, self.store, self.ex, self.echo, self.progress = plan, store, executor, echo, progress
        self.tg = TaskGraph(plan, DATASET)
        self.streaming = all(hasattr(executor, a) for a in ("submit", "wait", "slots"))
        self.waiting = {t: len(d) for t, d in self.tg.deps.items()}  # task -> upstream tasks not ended yet
        self.ready = [(self.tg.priority(t), t) for t, n in self.waiting.items() if n == 0]
        heapq.heapify(self.ready)
        self.in_flight: dict[str, list[tuple[tuple[str, str], Outcome]]] = {}  # run key -> [task, its twins]
        self.left = {name: len(parts) for name, parts in self.tg.parts.items()}  # parts not ended, per node
        self.failures: dict[str, dict[str, int]] = {}  # node -> {error: parts that failed with it}
        self.launched: dict[str, float] = {}  # node -> when its first task started
        self.n_launched = self.n_ended = 0
        self.bar = None
        for name in self.tg.parts:
            plan.out[name] = {}

    def go(self) -> None:
        try:
            while self.ready or self.in_flight:
                batch: list[TaskSpec] = []
                slots = self.ex.slots if self.streaming else float("inf")
                while self.ready and len(self.in_flight) < slots:
                    spec = self._start(heapq.heappop(self.ready)[1])
                    if spec is not None:
                        self.n_launched += 1
                        self.launched.setdefault(spec.node, time.perf_counter())
                        if self.streaming:
                            self.ex.submit(self.store.url, spec, priority=self.tg.downstream[(spec.node, spec.log or DATASET)])
                        else:
                            batch.append(spec)
                if not self.in_flight:
                    continue
                self._show()
                for spec, res in (self.ex.wait() if self.streaming else self.ex.map(self.store.url, batch)):
                    self._ended(spec, res)
        finally:
            if self.bar:
                self.bar.close()
        for name, parts in self.tg.parts.items():  # outcomes in partition order, as planned
            self.plan.out[name] = {p: self.plan.out[name][p] for p in parts if p in self.plan.out[name]}

    def _start(self, task: tuple[str, str]) -> TaskSpec | None:
        """Plan one task: ends it at once if it cannot run or is cached; returns the spec to run, if any."""
        name, part = task
        spec, oc = self.plan.spec(self.tg.nodes[name], part)
        if spec is None:
            if oc.state == "failed":
                self._failed(name, oc.label, oc.error)
            self._end(task, oc)
            return None
        rec = self.store.get_record(spec.key)
        if rec is not None:
            oc.state, oc.output = "done", rec["objects"]["output"]
            self.store.set_ref(f"{name}/{part}", oc.key)
            self._end(task, oc)
            return None
        if spec.key in self.in_flight:  # the same work under another part (e.g. evaluate.base of two demos of one task)
            self.in_flight[spec.key].append((task, oc))
            return None
        self.in_flight[spec.key] = [(task, oc)]
        return spec

    def _ended(self, spec: TaskSpec, res: dict) -> None:
        (task, oc), *twins = self.in_flight.pop(spec.key)
        self.store.set_ref(f"{spec.node}/{spec.log or DATASET}", spec.key)
        if res["status"] == "failed":
            oc.state, oc.error = "failed", res["error"]
            if self.store.get_failure(spec.key) is None:  # the worker died before recording it
                self.store.put_failure(spec.key, {"key": spec.key, "node": spec.node, "log": spec.log,
                                                  "label": spec.label, "error": res["error"],
                                                  "type": "WorkerDied", "created_unix": time.time()})
            self._failed(spec.node, oc.label, res["error"])
        else:
            oc.state, oc.output = ("ran" if res["status"] == "ran" else "done"), res["output"]
        self.n_ended += 1
        self._end(task, oc)
        for twin, toc in twins:
            toc.state, toc.output, toc.error = (("failed", None, oc.error) if oc.state == "failed"
                                                else ("done", oc.output, None))
            self.store.set_ref(f"{twin[0]}/{twin[1]}", spec.key)
            self._end(twin, toc)

    def _end(self, task: tuple[str, str], oc: Outcome) -> None:
        name, part = task
        self.plan.out[name][part] = oc
        for child in self.tg.children[task]:
            self.waiting[child] -= 1
            if self.waiting[child] == 0:
                heapq.heappush(self.ready, (self.tg.priority(child), child))
        self.left[name] -= 1
        if self.left[name] == 0:
            self._node_done(name)

    def _failed(self, node: str, label: str, error: str) -> None:
        """Print a failure: in full the first ``SHOWN_FAILURES`` times a node fails with one error, then
        counted (``_node_done`` says how many more); ``hand status`` lists every failed part."""
        seen = self.failures.setdefault(node, {})
        n = seen[error] = seen.get(error, 0) + 1
        if n <= SHOWN_FAILURES:
            self.echo(f"FAILED {node} {label}: {error}")

    def _node_done(self, name: str) -> None:
        for error, n in self.failures.get(name, {}).items():
            if n > SHOWN_FAILURES:
                self.echo(f"FAILED {name}: {n - SHOWN_FAILURES} more parts with the same error "
                          f"({error.splitlines()[0][:80]}...); `hand status` lists them")
        if name not in self.launched:  # the runner prints a line only when it ran something
            return
        outs = self.plan.out[name]
        n_ran = _count(outs, "ran")
        self.echo(f"{name:<18} ran {n_ran}, cached {len(outs) - n_ran - _count(outs, 'failed', 'blocked')}, "
                  f"failed {_count(outs, 'failed')}, blocked {_count(outs, 'blocked')} "
                  f"({time.perf_counter() - self.launched[name]:.1f} s)")

    def _show(self) -> None:
        """One task bar for the run (a terminal only: no bar noise in logs or CI), named by what runs."""
        if not self.progress or not sys.stderr.isatty() or self.n_launched <= 1:
            return
        if self.bar is None:
            from tqdm import tqdm

            self.bar = tqdm(total=0, unit="task", file=sys.stderr, leave=False)
        running = sorted({t[0] for entries in self.in_flight.values() for t, _ in entries[:1]})
        self.bar.total, self.bar.n = self.n_launched, self.n_ended
        self.bar.set_description(", ".join(running[:3]) + (" ..." if len(running) > 3 else ""), refresh=False)
        self.bar.refresh()


def _count(outs: dict[str, Outcome], *states: str) -> int:
    return sum(o.state in states for o in outs.values())


def failed(plan: Plan) -> list[Outcome]:
    return [o for outs in plan.out.values() for o in outs.values() if o.state == "failed"]


def status(store: Store, cfg: ProjectConfig, targets: list[str], graph=None) -> Plan:
    """Like ``run`` but executes nothing: done, stale, failed (with the error) or pending."""
    plan = Plan(store, cfg, targets, graph)
    for node in plan.nodes:
        outs: dict[str, Outcome] = {}
        for part in plan.parts(node):
            spec, oc = plan.spec(node, part)
            outs[part] = oc
            ref = store.get_ref(f"{node.name}/{part}")
            if spec is None and oc.state == "failed":  # an unreadable folder entry
                continue
            if spec is None:
                oc.state = "stale" if ref else "pending"
                if ref and (f := store.get_failure(ref)):
                    oc.state, oc.error = "failed", f["error"]
                continue
            rec = store.get_record(spec.key)
            if rec is not None:
                oc.state, oc.output = "done", rec["objects"]["output"]
            elif f := store.get_failure(spec.key):
                oc.state, oc.error = "failed", f["error"]
            elif ref and ref != spec.key:
                oc.state = "stale"
            else:
                oc.state = "pending"
        plan.out[node.name] = outs
    return plan
