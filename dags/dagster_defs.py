"""Dagster definitions, generated from the stage graph (dags/graph.py) -- nothing written twice.

    HAND_STORE=.hand/store HAND_CONFIG=configs/lab.toml dagster dev -f dags/dagster_defs.py

What is generated (``build_definitions(graph)``):
- one asset per graph node, key = the node name split on "." (``retrieve.hand`` -> retrieve/hand),
  depending on the node's upstream nodes;
- nodes that run per log and need no whole-dataset result (ingest, groundtruth, point, track,
  segment, paths, embed) are partitioned by the dynamic partition ``raw_logs``: one partition per
  raw log, keyed by its content hash (the runner's log id);
- every other node (index, pretrain, reports, and retrieve/finetune/evaluate, which need the index
  or the base policy) is one unpartitioned asset over all logs;
- sensor ``new_raw_logs``: hashes the raw folders, adds unseen logs as partitions and requests one
  ``process_log`` run per new log (run key = content hash, so a log is never requested twice);
- schedule ``reprocess_all`` (cron, default 03:00 daily): the unpartitioned assets, each of which
  brings its whole closure up to date for every log.

Every asset body calls ``pipeline.runner.run`` for its node. Dagster only orchestrates: run keys,
caching, the store and the executor (local pool or Dask, from ``[run]``) stay the runner's.
This is the only module that imports dagster (extra ``dagster``). No ``from __future__ import
annotations`` here: Dagster reads the resource parameters' annotations at definition time.
"""
import dataclasses
import os
from collections import Counter
from typing import Any

try:
    import dagster as dg
except ImportError:  # pragma: no cover - exercised only without the extra
    from pipeline.errors import MissingExtraError

    raise MissingExtraError("dagster", "dagster", "dags/dagster_defs.py (scheduled reprocessing)") from None

from dags.graph import GRAPH, nodes
from dags.nodes import ROLES, Node
from pipeline.project import DatasetConfig, ProjectConfig, load_project
from pipeline.runner import Plan, failed, run

PARTITIONS = "raw_logs"


class HandResource(dg.ConfigurableResource):
    """Where the pipeline's store and config are: the same as `hand --store S --config C`."""

    store: str = ".hand/store"
    config: str = ""  # TOML config file; empty = built-in defaults

    def project(self) -> ProjectConfig:
        return load_project(self.config or None)

    def open(self):
        from stores import open_store

        return open_store(self.store)


def asset_key(node_name: str) -> dg.AssetKey:
    return dg.AssetKey(node_name.split("."))


def per_log_nodes(graph: tuple[Node, ...]) -> set[str]:
    """Nodes run per log whose whole closure is per log: they can run for one new log alone."""
    out: set[str] = set()
    for n in graph:  # topological order
        if n.per != "dataset" and all(i.node == "raw" or (i.scope == "same" and i.node in out) for i in n.inputs):
            out.add(n.name)
    return out


def _one_log(cfg: ProjectConfig, path: str, role: str) -> ProjectConfig:
    """The project config with its dataset narrowed to one raw log (same run keys for that log)."""
    ds = DatasetConfig(**{r: ((path,) if r == role else ()) for r in ROLES})
    return dataclasses.replace(cfg, dataset=ds)


def _check(plan, node: str, part: str | None) -> list[str]:
    """Raise if ``part`` (one log) or every task of ``node`` failed; else the quarantined labels.

    As in `hand run`, one bad log does not stop the others: a whole-dataset asset still
    materialises over the logs that succeeded, and lists the quarantined ones in its metadata.
    """
    outs = plan.out[node]
    mine = [outs[part]] if part in outs else [] if part else list(outs.values())
    bad = [o for o in mine if o.state in ("failed", "blocked")]
    if bad and len(bad) == len(mine):
        raise dg.Failure(description=f"{node} {bad[0].label}: {bad[0].state}: {bad[0].error}. See `hand status {node}`")
    return sorted(f"{o.node} {o.label}" for o in failed(plan))


def _make_asset(node: Node, graph: tuple[Node, ...], partitioned: bool, pdef) -> dg.AssetsDefinition:
    deps = sorted({i.node for i in node.inputs if i.node != "raw"})

    @dg.asset(key=asset_key(node.name), deps=[asset_key(d) for d in deps], partitions_def=pdef if partitioned else None,
              description=node.doc or f"stage {node.stage} ({node.module})",
              group_name="per_log" if partitioned else "dataset", kinds={"python"})
    def _asset(context: dg.AssetExecutionContext, hand: HandResource) -> dg.MaterializeResult:
        store, cfg = hand.open(), hand.project()
        if partitioned:
            log_id = context.partition_key
            log = Plan(store, cfg, [], graph).by_id.get(log_id)
            if log is None:
                raise dg.Failure(description=f"raw log {log_id} is no longer in the raw folders. Fix: restore it, "
                                             f"or delete the partition in the Dagster UI")
            cfg = _one_log(cfg, str(log.path), log.role)
        plan = run(store, cfg, [node.name], echo=context.log.info, graph=graph)
        quarantined = _check(plan, node.name, context.partition_key if partitioned else None)
        if quarantined:
            context.log.warning(f"{len(quarantined)} task(s) failed and were quarantined: {quarantined[:5]}")
        outs = plan.out[node.name]
        states = Counter(o.state for o in outs.values())
        meta: dict[str, Any] = {"states": dict(states), "tasks": len(outs), "quarantined": quarantined}
        if partitioned and (oc := outs.get(context.partition_key)):
            meta.update(run_key=oc.key or "", output=oc.output or "", state=oc.state)
        elif partitioned:
            meta["state"] = f"not applicable: {node.name} runs per {node.per} log"
        return dg.MaterializeResult(metadata=meta)

    return _asset


def build_definitions(graph: tuple[Node, ...] = GRAPH, store: str | None = None, config: str | None = None,
                      cron: str = "0 3 * * *", sensor_interval_s: int = 60) -> dg.Definitions:
    nodes(graph)  # validates the wiring
    raw_logs = dg.DynamicPartitionsDefinition(name=PARTITIONS)
    per_log = per_log_nodes(graph)
    assets = [_make_asset(n, graph, n.name in per_log, raw_logs) for n in graph]
    jobs, sensors, schedules = [], [], []
    if per_log:
        process_log = dg.define_asset_job("process_log", selection=[asset_key(n) for n in sorted(per_log)],
                                          description="the per-log stages of one raw log")
        jobs.append(process_log)

        @dg.sensor(name="new_raw_logs", job=process_log, minimum_interval_seconds=sensor_interval_s,
                   default_status=dg.DefaultSensorStatus.RUNNING, description="one process_log run per new raw log")
        def new_raw_logs(context: dg.SensorEvaluationContext, hand: HandResource):
            plan = Plan(hand.open(), hand.project(), [], graph)  # finds and hashes the raw logs, as `hand run` does
            known = set(context.instance.get_dynamic_partitions(PARTITIONS))
            new = [lg for lg in sorted(plan.by_id.values(), key=lambda lg: str(lg.path)) if lg.log_id not in known]
            if not new:
                return dg.SkipReason(f"no new raw logs ({len(known)} known)")
            return dg.SensorResult(
                run_requests=[dg.RunRequest(run_key=lg.log_id, partition_key=lg.log_id,
                                            tags={"hand/log": lg.path.name, "hand/role": lg.role}) for lg in new],
                dynamic_partitions_requests=[raw_logs.build_add_request([lg.log_id for lg in new])],
            )

        sensors.append(new_raw_logs)
    whole = [asset_key(n.name) for n in graph if n.name not in per_log]
    if whole:
        reprocess = dg.define_asset_job("reprocess_all", selection=whole,
                                        description="every whole-dataset stage, bringing all logs up to date")
        jobs.append(reprocess)
        schedules.append(dg.ScheduleDefinition(name="reprocess_all_schedule", job=reprocess, cron_schedule=cron,
                                               default_status=dg.DefaultScheduleStatus.RUNNING))
    hand = HandResource(store=store or os.environ.get("HAND_STORE", ".hand/store"),
                        config=config if config is not None else os.environ.get("HAND_CONFIG", ""))
    return dg.Definitions(assets=assets, jobs=jobs, sensors=sensors, schedules=schedules, resources={"hand": hand})


defs = build_definitions()  # what `dagster dev -f dags/dagster_defs.py` loads
