"""Oracle fine-tune: adapt the base policy to ground-truth windows (retrieve.oracle) instead of
retrieved ones, and evaluate. It separates the policy's limit from retrieval's: if the policy
fails a task even on the right windows, better retrieval cannot fix it.

    .venv/bin/python bench/oracle_finetune.py [--config configs/dev.toml] [--store .hand/store] [--seeds 3] \
        [--tasks reach_green_block] [--methods oracle hand] [--set stages.evaluate.trials=20]

Runs (cached) everything up to ``retrieve.oracle`` and ``pretrain`` through the runner, then per
demo and fine-tune seed one adapter and ``[stages.evaluate] trials`` rollouts on that config's
evaluation seeds (configs/dev.toml, the default: dev seeds, for tuning; configs/benchmark.toml for
reporting). Prints successes with Wilson intervals, side by side with HAND's retrieved windows.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--seeds", type=int, default=3, help="fine-tune seeds per demo")
    ap.add_argument("--tasks", nargs="*", default=None, help="only these tasks")
    ap.add_argument("--methods", nargs="*", default=["oracle", "hand"], help="retrievals to fine-tune on")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    args = ap.parse_args()

    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import DATASET, run
    from pipeline.stages import evaluate, finetune
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(args.config, ["dataset.probe=[]", "sim.probe_tasks=[]", "sim.probe_ood=false", "run.viz=false"]
                       + args.sets)
    st = open_store(args.store)
    plan = run(st, cfg, [f"retrieve.{m}" for m in args.methods] + ["pretrain"], echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    play = {lg.log_id for lg in plan.logs["play"]}
    episodes = {lid: get(o.output) for lid, o in plan.out["ingest"].items() if lid in play and o.output}
    ft = build(finetune.FinetuneParams, cfg.stage_params("finetune"), "stages.finetune")
    ev_cfg = cfg.stage_params("evaluate")
    rows = {}
    for lg in plan.logs["demo"]:
        demo = get(plan.out["ingest"][lg.log_id].output)
        task = demo.meta["task"]
        if args.tasks and task not in args.tasks:
            continue
        for method in args.methods:
            ret = get(plan.out[f"retrieve.{method}"][lg.log_id].output)
            k = n = 0
            for s in range(args.seeds):
                ad = finetune.run(finetune.FinetuneParams(**{**vars(ft), "seed": s}),
                                  {"base": base, "retrieved": ret, "episodes": episodes})
                ep = build(evaluate.EvaluateParams, {**ev_cfg, "replica": s, "record_trials": 0}, "stages.evaluate")
                out = evaluate.run(ep, {"base": base, "adapter": ad, "demo": demo})
                k, n = k + int(out.arrays["success"].sum()), n + len(out.arrays["success"])
            rows.setdefault(task, {})[method] = {"success": k, "trials": n, "ci95": wilson(k, n)}
            print(f"{task:20s} {method:7s} {k}/{n}  Wilson 95% {wilson(k, n)}", flush=True)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
