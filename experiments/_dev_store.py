"""What the dev-seed diagnostics load from a store: ``open_plan``, a config's nodes' outputs (every part
done); ``open_dev``, also its base and evaluate params, refusing a config whose trials are not on dev
seeds (sim/seeds.py); and ``gt_label``, a play window's ground-truth label as the retrieval report
scores it (pipeline/retrieval/labels.py)."""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any


@dataclass
class DevStore:
    cfg: Any  # the project config, with the --set overrides
    store: Any
    plan: Any  # runner.status of the nodes asked for
    base: Any  # the pretrained base's artefact
    ep: Any  # the config's EvaluateParams

    def get(self, oid: str):
        from schemas.artefact import Artefact
        return Artefact.from_bytes(self.store.get(oid))

    def outputs(self, node: str) -> dict[str, Any]:
        """{log id: artefact} of a node's done outputs, by log id."""
        return {lid: self.get(o.output) for lid, o in sorted(self.plan.out.get(node, {}).items()) if o.output}


def open_plan(config: str, store: str, sets: list[str], nodes: list[str]):
    """-> (the project config, the store, runner.status of ``nodes``), refusing a node with a part not done
    (the message says what to run)."""
    from pipeline.project import load_project
    from pipeline.runner import status
    from stores import open_store

    cfg = load_project(config, ["run.viz=false", *sets])
    st = open_store(store)
    plan = status(st, cfg, nodes)
    todo = [n for n in nodes if any(o.output is None for o in plan.out.get(n, {}).values())]
    if todo:
        sets_ = "".join(f" --set {x}" for x in sets)
        raise SystemExit(f"{', '.join(todo)} not done in {store} for {config}: run "
                         f"`hand --config {config}{sets_} run {' '.join(todo)}` first")
    return cfg, st, plan


def open_dev(config: str, store: str, sets: list[str], nodes: list[str]) -> DevStore:
    from pipeline.config import build
    from pipeline.runner import DATASET
    from pipeline.stages.evaluate import EvaluateParams
    from sim.seeds import split_of

    cfg, st, plan = open_plan(config, store, sets, ["pretrain", *nodes])
    ep = build(EvaluateParams, {k: v for k, v in cfg.stage_params("evaluate").items()
                                if k in EvaluateParams.__dataclass_fields__}, "stages.evaluate")
    if split_of(int(ep.seed), "eval") != "dev":
        raise SystemExit(f"--config evaluates on seed {ep.seed}, not a dev seed: this diagnostic runs on dev seeds only")
    d = DevStore(cfg, st, plan, None, ep)
    d.base = d.get(plan.out["pretrain"][DATASET].output)
    return d


def dev_parser(doc: str, config: str):
    """An experiment's ArgumentParser: its description is the first paragraph of ``doc``, with
    ``--config`` (default ``config``), ``--store`` and ``--set`` (``add_set_flag``)."""
    import argparse

    ap = argparse.ArgumentParser(description=doc.split("\n\n")[0])
    ap.add_argument("--config", default=config)
    ap.add_argument("--store", default=".hand/store")
    add_set_flag(ap)
    return ap


def add_set_flag(ap) -> None:
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override, as `hand --set` (e.g. stages.pretrain.seed=1: another base)")


def gt_label(gt, start: int, end: int) -> str | None:
    """The ground-truth label of frames [start, end) of a groundtruth artefact (majority, None = idle)."""
    from pipeline.retrieval.labels import task_ids, window_label
    return window_label(task_ids(gt), list(gt.meta.get("labels", [])), start, end)
