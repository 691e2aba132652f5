"""What the dev-seed policy diagnostics load from a store: the config's base, its nodes' outputs and
the evaluate params, refusing a config whose trials are not on dev seeds (sim/seeds.py)."""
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


def open_dev(config: str, store: str, sets: list[str], nodes: list[str]) -> DevStore:
    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages.evaluate import EvaluateParams
    from sim.seeds import split_of
    from stores import open_store

    cfg = load_project(config, ["run.viz=false", *sets])
    st = open_store(store)
    plan = status(st, cfg, ["pretrain", *nodes])
    todo = [n for n in ["pretrain", *nodes] if any(o.output is None for o in plan.out.get(n, {}).values())]
    if todo:
        sets_ = "".join(f" --set {x}" for x in sets)
        raise SystemExit(f"{', '.join(todo)} not done in {store} for {config}: run "
                         f"`hand --config {config}{sets_} run {' '.join(todo)}` first")
    ep = build(EvaluateParams, {k: v for k, v in cfg.stage_params("evaluate").items()
                                if k in EvaluateParams.__dataclass_fields__}, "stages.evaluate")
    if split_of(int(ep.seed), "eval") != "dev":
        raise SystemExit(f"--config evaluates on seed {ep.seed}, not a dev seed: this diagnostic runs on dev seeds only")
    d = DevStore(cfg, st, plan, None, ep)
    d.base = d.get(plan.out["pretrain"][DATASET].output)
    return d


def add_set_flag(ap) -> None:
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE",
                    help="config override, as `hand --set` (e.g. stages.pretrain.seed=1: another base)")
