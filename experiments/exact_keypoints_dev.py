"""Dev experiment: shift augmentation that leaves the colour keypoints exact (issue 11, reach).

Pretraining shifts each view by up to ``augment_px`` px, which also moves the weight-free colour
keypoints (object positions) while the proprio stays put (docs/findings/policy.md). This trains
a base in process with ``TrainSpec.exact_colour_keypoints = True`` -- the keypoints read from the
unshifted views, the conv features from the shifted ones -- with every other pretrain param as
configured, then fine-tunes HAND on each dev demo's stored retrieval and evaluates it (and the
base) on the dev trial seeds. Nothing is stored; it prints successes with Wilson intervals.

    MUJOCO_GL=egl .venv/bin/python experiments/exact_keypoints_dev.py --store .hand/store [--trials 20]

Needs a store that ran `experiments/policy_dev.py` (configs/dev.toml): ingest, retrieve.hand, pretrain inputs.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from dataclasses import replace
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--trials", type=int, default=20)
    ap.add_argument("--steps", type=int, default=None, help="pretrain steps (default: the config's)")
    a = ap.parse_args()

    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import status
    from pipeline.stages import evaluate, finetune, pretrain
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from sim.seeds import split_of
    from stores import open_store

    cfg = load_project(a.config, ["dataset.probe=[]", "run.viz=false"])
    if split_of(int(cfg.sim.get("demo_seed", 1000))) != "dev":
        raise SystemExit("this tunes: use a config with dev demo seeds (configs/dev.toml)")
    st = open_store(a.store)
    plan = status(st, cfg, ["retrieve.hand", "pretrain"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    play_ids = set(plan.playset_ids()) or {lg.log_id for lg in plan.logs["play"]}
    episodes = {lid: get(o.output) for lid, o in plan.out["ingest"].items() if lid in play_ids and o.output}
    pp = build(pretrain.PretrainParams, {**cfg.stage_params("pretrain"), "goal": "none",  # as when it was measured
                                         **({"steps": a.steps} if a.steps else {})},
               "stages.pretrain")
    spec = pp.train_spec
    pretrain.PretrainParams.train_spec = lambda self, cache_obs=False: replace(spec(cache_obs), exact_colour_keypoints=True)
    t0 = time.perf_counter()
    base = pretrain.run(pp, {"episodes": episodes})
    print(f"pretrained with exact colour keypoints in {time.perf_counter() - t0:.0f} s "
          f"({base.meta['train']['steps']} steps)", flush=True)
    ft = build(finetune.FinetuneParams, cfg.stage_params("finetune"), "stages.finetune")
    ev = build(evaluate.EvaluateParams, {**cfg.stage_params("evaluate"), "trials": a.trials, "record_trials": 0},
               "stages.evaluate")
    rows = {}
    for lg in plan.logs["demo"]:
        demo = get(plan.out["ingest"][lg.log_id].output)
        ret = get(plan.out["retrieve.hand"][lg.log_id].output)
        task = demo.meta["task"]
        eps = {lid: episodes[lid] if lid in episodes else get(plan.out["ingest"][lid].output)
               for lid in ret.meta["log_ids"] if lid in plan.out["ingest"]}
        adapter = finetune.run(ft, {"base": base, "retrieved": ret, "episodes": eps})
        for name, inp in (("hand", {"adapter": adapter}), ("base", {})):
            p = ev if name == "hand" else replace(ev, policy="base")
            out = evaluate.run(p, {"base": base, "demo": demo, **inp})
            k, n = int(out.arrays["success"].sum()), len(out.arrays["success"])
            rows.setdefault(name, {})[task] = {"success": k, "trials": n, "ci95": wilson(k, n)}
            print(f"{task:20s} {name:5s} {k}/{n}  Wilson 95% {wilson(k, n)}", flush=True)
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
