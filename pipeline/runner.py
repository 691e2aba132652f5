"""The runner: walks the graph from dags/, skips up-to-date (stage, log) pairs, runs the rest.

For each node in topological order it plans one task per partition (a log, or the whole
dataset), computes the run key -- sha256 of canonical JSON over (stage name, stage version,
params, input content ids) -- and hands the tasks whose record is missing to the executor.
A failed task quarantines its log: downstream tasks of that log are skipped, every other log
still completes, and the run exits non-zero.
"""
from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from dags.graph import closure, graph_for, load_stage
from dags.nodes import PER_ROLES, Node
from pipeline.config import build, to_dict
from pipeline.params import key_params
from pipeline.project import ProjectConfig
from pipeline import playset
from pipeline.rawlogs import HashCache, check_folders, collect
from pipeline.stage import RawLog
from pipeline.task import TaskSpec
from schemas.artefact import Artefact, canonical_json
from stores.base import Store, sha256_hex

DATASET = "dataset"  # partition id of whole-dataset nodes


def run_key(stage: str, version: int, params: dict[str, Any], input_ids: dict[str, Any]) -> str:
    """The cache key of one run. Pinned by a test: changing this invalidates every store."""
    return sha256_hex(canonical_json({"stage": stage, "version": version, "params": params, "inputs": input_ids}).encode())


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
    """The project's graph: its fine-tune seeds, and the goal cue's edges where its base reads one."""
    from pipeline.stages.pretrain import PretrainParams

    goal = cfg.stage_params("pretrain").get("goal", PretrainParams.goal) != "none"
    return graph_for(cfg.run.policy_seeds, goal)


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
            merged = {**self.cfg.stage_params(stage.name), **node.params}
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
            viz=self.cfg.run.viz,
            # a mapping, or a function of the params (e.g. a GPU only for a model backend)
            resources=dict(stage.resources(params) if callable(stage.resources) else stage.resources),
        )
        return spec, Outcome(node.name, part, label, "pending", key=key, raw=sorted(raw))


def _progress(total: int, desc: str, enabled: bool):
    if not enabled or total <= 1 or not sys.stderr.isatty():  # no bar noise in logs / CI
        return None
    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="task", file=sys.stderr, leave=False)


def run(store: Store, cfg: ProjectConfig, targets: list[str], executor=None, echo=print, graph=None) -> Plan:
    """Bring ``targets`` (default: everything) up to date. Returns the plan with outcomes."""
    from pipeline.executors import make_executor

    plan = Plan(store, cfg, targets, graph)
    if any(i.scope == "playset" for n in plan.nodes for i in n.inputs):
        plan.take_first_playset()
    own = executor is None
    executor = executor or make_executor(cfg.run.executor, jobs=cfg.run.jobs, scheduler=cfg.run.scheduler)
    try:
        for node in plan.nodes:
            outs: dict[str, Outcome] = {}
            todo: list[TaskSpec] = []
            twins: dict[str, list[str]] = {}  # run key -> the other parts with that key (computed once)
            for part in plan.parts(node):
                spec, oc = plan.spec(node, part)
                outs[part] = oc
                if spec is None:
                    if oc.state == "failed":
                        echo(f"FAILED {node.name} {oc.label}: {oc.error}")
                    continue
                rec = store.get_record(spec.key)
                if rec is not None:
                    oc.state, oc.output = "done", rec["objects"]["output"]
                elif spec.key in twins:  # e.g. evaluate.base of two demos of one task
                    twins[spec.key].append(part)
                else:
                    twins[spec.key] = []
                    todo.append(spec)
            plan.out[node.name] = outs
            if todo:
                t0 = time.perf_counter()
                bar = _progress(len(todo), node.name, cfg.run.progress)
                for spec, res in executor.map(store.url, todo):
                    oc = outs[spec.log or DATASET]
                    store.set_ref(f"{node.name}/{spec.log or DATASET}", spec.key)
                    if res["status"] == "failed":
                        oc.state, oc.error = "failed", res["error"]
                        if store.get_failure(spec.key) is None:  # the worker died before recording it
                            store.put_failure(spec.key, {"key": spec.key, "node": node.name, "log": spec.log,
                                                            "label": spec.label, "error": res["error"],
                                                            "type": "WorkerDied", "created_unix": time.time()})
                        echo(f"FAILED {node.name} {oc.label}: {res['error']}")
                    else:
                        oc.state, oc.output = ("ran" if res["status"] == "ran" else "done"), res["output"]
                    for twin in twins[spec.key]:
                        outs[twin].state, outs[twin].output, outs[twin].error = (
                            ("failed", None, oc.error) if oc.state == "failed" else ("done", oc.output, None))
                        store.set_ref(f"{node.name}/{twin}", spec.key)
                    if bar:
                        bar.update(1)
                if bar:
                    bar.close()
                n_ran = sum(o.state == "ran" for o in outs.values())
                echo(f"{node.name:<18} ran {n_ran}, cached {len(outs) - n_ran - _count(outs, 'failed', 'blocked')}, "
                     f"failed {_count(outs, 'failed')}, blocked {_count(outs, 'blocked')} "
                     f"({time.perf_counter() - t0:.1f} s)")
            for part, oc in outs.items():
                if oc.state == "done" and oc.key:
                    store.set_ref(f"{node.name}/{part}", oc.key)
    finally:
        if own:
            executor.close()
    return plan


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
