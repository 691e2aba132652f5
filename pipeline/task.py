"""Run one (stage, partition) task: load inputs, run the pure stage, store output + record.

This is what an executor ships to a worker. The spec (``TaskSpec``) is a frozen dataclass of
plain data, so any executor (a local process pool, Dask) can carry it. Under the store's lock on the run key, a task whose record
already exists returns at once -- two runners never do the same work twice.
"""
from __future__ import annotations

import os
import socket
import time
import traceback
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.errors import HandError
from schemas.artefact import Artefact
from schemas.validate import check_artefact


@dataclass(frozen=True)
class TaskSpec:
    """One (stage, partition) task, as the runner plans it and a worker runs it."""

    key: str  # the run key (pipeline.runner.run_key)
    node: str  # graph node, e.g. "retrieve.strap"
    stage: str  # stage name in pipeline.stage.STAGES
    module: str  # module that registers the stage (imported by the worker)
    params: dict[str, Any]  # the stage's full params as plain JSON (the key covers pipeline.params.key_params)
    inputs: dict[str, dict[str, Any]]  # input name -> {"scope": ..., "value": object id | [[log id, oid]] | raw log}
    input_ids: dict[str, Any]  # input name -> content ids, as in the key
    log: str | None  # log id, or None for a whole-dataset task
    label: str  # "file.mcap@1a2b3c4d" or "dataset"
    raw: list[str] = field(default_factory=list)  # raw log ids upstream (lineage)
    viz: bool = False  # also store a Rerun recording
    resources: dict[str, float] = field(default_factory=dict)  # worker resources, e.g. {"GPU": 1} (Dask)
    # step bars in this task's training loop (pipeline.stage.TaskContext); not in the key. An executor
    # that runs the task away from the runner's terminal clears it
    progress: bool = False


def load_inputs(store, spec: TaskSpec) -> dict[str, Any]:
    """The loaded inputs a task's stage ``run`` receives (artefacts from the store, raw logs as paths)."""
    from pipeline.stage import RawLog

    out: dict[str, Any] = {}
    for name, inp in spec.inputs.items():
        scope, value = inp["scope"], inp["value"]
        if not inp.get("load", True):  # ids only (In.load = False): an object id, or {log id: object id}
            out[name] = value if scope in ("same", "one") else {lid: oid for lid, oid in value}
        elif scope == "raw":
            out[name] = RawLog(Path(value["path"]), value["log_id"], value["kind"], value["role"])
        elif scope in ("same", "one"):
            out[name] = Artefact.from_bytes(store.get(value), f"{spec.node} input {name}")
        else:  # a dict over logs, ordered by log id
            out[name] = {lid: Artefact.from_bytes(store.get(oid), f"{spec.node} input {name}") for lid, oid in value}
    return out


def execute(store_url: str, spec: TaskSpec) -> dict[str, Any]:
    """Returns {"status": "ran"|"cached"|"failed", "output": oid, "error": str, "seconds": float}."""
    from dags.graph import stage_from
    from pipeline.config import build
    from pipeline.stage import TaskContext
    from stores import open_store

    store = open_store(store_url)
    key = spec.key
    t0 = time.perf_counter()
    with store.lock(key):
        rec = store.get_record(key)
        if rec is not None:
            return {"status": "cached", "output": rec["objects"]["output"], "seconds": 0.0}
        try:
            stage = stage_from(spec.module, spec.stage)
            params = build(stage.params, spec.params, f"stages.{stage.name}")
            inputs = load_inputs(store, spec)
            art = stage.call(params, inputs, TaskContext(progress=spec.progress))
            if not isinstance(art, Artefact):
                raise TypeError(f"stage {stage.name} returned {type(art).__name__}, not an Artefact")
            check_artefact(stage.name, stage.schema, art)  # binding: a layout drift fails here, unstored
            output = store.put(art.to_bytes())
            objects = {"output": output}
            if spec.viz:
                from viz import record as viz_record

                rrd = viz_record(stage.name, params, inputs, art, title=spec.label, node=spec.node, log_id=spec.log)
                if rrd:
                    objects["recording"] = store.put(rrd)
            seconds = time.perf_counter() - t0
            store.put_record(key, {
                "key": key, "node": spec.node, "stage": stage.name, "version": stage.version,
                "params": spec.params, "inputs": spec.input_ids, "objects": objects,
                "log": spec.log, "label": spec.label, "raw": spec.raw,
                "schema": [art.schema, art.version], "seconds": round(seconds, 4),
                "created_unix": time.time(), "host": socket.gethostname(), "pid": os.getpid(),
            })
            store.clear_failure(key)
            return {"status": "ran", "output": output, "seconds": seconds}
        except Exception as e:  # noqa: BLE001 - quarantine this task, keep the run going
            msg = str(e) if isinstance(e, HandError) else f"{type(e).__name__}: {e}"
            store.put_failure(key, {
                "key": key, "node": spec.node, "log": spec.log, "label": spec.label,
                "error": msg, "type": type(e).__name__, "traceback": traceback.format_exc(limit=8),
                "created_unix": time.time(),
            })
            return {"status": "failed", "error": msg, "seconds": time.perf_counter() - t0}
