"""Oracle fine-tune: adapt the base policy to ground-truth windows (retrieve.oracle) instead of
retrieved ones, and evaluate. It separates the policy's limit from retrieval's: if the policy
fails a task even on the right windows, better retrieval cannot fix it.

    .venv/bin/python experiments/oracle_finetune.py [--config configs/dev.toml] [--store .hand/store] [--seeds 3] \
        [--tasks reach_green_block] [--methods oracle hand] [--set stages.evaluate.trials=20]

Runs (cached) everything up to ``retrieve.oracle`` and ``pretrain`` through the runner, then per
demo and fine-tune seed one adapter and ``[stages.evaluate] trials`` rollouts on that config's
evaluation seeds (configs/dev.toml, the default: dev seeds, for tuning; configs/benchmark.toml for
reporting). Prints successes with Wilson intervals, side by side with HAND's retrieved windows.

``--adapt transformer`` is a diagnostic, not a product option: instead of LoRA adapters it trains
every transformer weight of the base (encoders frozen, observation tokens cached, as for LoRA), so
it tells whether an adapter's rank or the base's starting point is what stops a task.
``--adapt fresh_transformer`` does the same from freshly initialised transformer weights on the
base's frozen encoders: it tells the encoders' features from the transformer's prior.
``--adapt transformer_ck`` also trains each view's colour-keypoint projection (no token cache, no
shift augmentation): whether re-weighting the weight-free colour centroids is what is missing.
``--adapt all`` trains every weight from the base's values (no token cache, no augmentation): set
against training from scratch, it tells whether the pretrained starting point helps or hurts.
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
    ap.add_argument("--adapt", choices=("lora", "transformer", "fresh_transformer", "transformer_ck", "all"), default="lora",
                    help="train LoRA adapters (the finetune stage), or every transformer weight of the base, "
                         "or a freshly initialised transformer on the base's frozen encoders, or the base's "
                         "transformer plus each view's colour-keypoint projection, or every weight of the "
                         "base (diagnostics)")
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
                fp = finetune.FinetuneParams(**{**vars(ft), "seed": s})
                ins = {"base": base, "retrieved": ret, "episodes": episodes}
                ad = (finetune.run(fp, ins) if args.adapt == "lora"
                      else transformer_finetune(fp, ins, fresh=args.adapt == "fresh_transformer",
                                           colour=args.adapt == "transformer_ck", everything=args.adapt == "all"))
                ep = build(evaluate.EvaluateParams, {**ev_cfg, "replica": s, "record_trials": 0}, "stages.evaluate")
                out = evaluate.run(ep, {"base": base, "adapter": ad, "demo": demo})
                k, n = k + int(out.arrays["success"].sum()), n + len(out.arrays["success"])
            rows.setdefault(task, {})[method] = {"success": k, "trials": n, "ci95": wilson(k, n)}
            print(f"{task:20s} {method:7s} {k}/{n}  Wilson 95% {wilson(k, n)}", flush=True)
    print(json.dumps(rows))


def transformer_finetune(p, inputs, fresh: bool = False, colour: bool = False, everything: bool = False):
    """Fine-tune every transformer weight of the base (blocks, queries, positions, head) on cached
    observation tokens, from the base's values or (``fresh``) re-initialised ones; -> a "full"
    policy artefact that ``evaluate`` runs as is."""
    from dataclasses import replace

    import torch

    from pipeline.policy.data import Normaliser
    from pipeline.policy.io import load_policy, policy_artefact, state_arrays
    from pipeline.policy.train import train
    from pipeline.stages.finetune import training_set

    base, cfg, data, extra = training_set(p, inputs)  # exactly what the finetune stage trains on
    model, _ = load_policy(base)
    torch.manual_seed(p.seed)
    if fresh:
        from pipeline.policy.model import ChunkPolicy

        init = ChunkPolicy(cfg).state_dict()  # seeded fresh weights; keep the base's encoders and proprio
        model.load_state_dict({k: (v if k.startswith(("encoders.", "proprio.")) else init[k])
                               for k, v in model.state_dict().items()})
    for name, w in model.named_parameters():
        w.requires_grad_(everything or not name.startswith(("encoders.", "proprio.")) or (colour and ".ck_proj." in name))
    params = [w for w in model.parameters() if w.requires_grad]
    spec = (p.train_spec(cache_obs=True) if not (colour or everything)
            else replace(p.train_spec(cache_obs=False), augment_px=0))
    summary = train(model, params, data, Normaliser(base.meta["norm"]), spec, desc="finetune (transformer)")
    return policy_artefact("full", state_arrays(model.state_dict()), cfg, base.meta["norm"], summary, **extra)


if __name__ == "__main__":
    main()
