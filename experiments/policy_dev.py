"""Dev-seed policy experiments: one variant of the config, HAND (and optionally base/blind) on the
DEV demo and evaluation seeds (configs/dev.toml: demo_seed 1000, trials from 10000), printed with
Wilson intervals. Use it to choose defaults; report with `make benchmark` (test seeds).

    .venv/bin/python experiments/policy_dev.py --store .hand/store --set stages.pretrain.proprio=[...] \\
        [--methods hand base] [--trials 20]

Only the hand demos are generated (no retrieval probes); the play data and every cached stage are
shared with `make demo` / `make benchmark` through the store.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--methods", nargs="*", default=["hand"])
    ap.add_argument("--trials", type=int, default=20)
    args = ap.parse_args()

    from pipeline.project import load_project
    from pipeline.runner import run
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from sim.dataset import ensure_demo_data
    from sim.seeds import split_of
    from stores import open_store

    fixed = ["dataset.probe=[]", "sim.probe_tasks=[]", "sim.probe_ood=false", "run.viz=false",
             f"stages.evaluate.trials={args.trials}", "stages.evaluate.record_trials=0"]
    cfg = load_project(args.config, fixed + args.sets)
    if split_of(int(cfg.sim.get("demo_seed", 1000))) != "dev" or \
            split_of(int(cfg.stages.get("evaluate", {}).get("seed", 10_000)), "eval") != "dev":
        raise SystemExit("policy_dev.py tunes: use dev demo and evaluation seeds (sim/seeds.py)")
    ensure_demo_data(dict(cfg.sim), cfg.resolve(cfg.dataset.play[0]), cfg.resolve(cfg.dataset.demo[0]), None,
                     jobs=cfg.run.jobs)
    st = open_store(args.store)
    t0 = time.perf_counter()
    plan = run(st, cfg, [f"evaluate.{m}" for m in args.methods], echo=lambda m: print(m, flush=True))
    rows = {}
    for m in args.methods:
        for lid, oc in sorted(plan.out.get(f"evaluate.{m}", {}).items()):
            if oc.output is None:
                print(f"evaluate.{m} {oc.label}: {oc.state} {oc.error}")
                continue
            ev = Artefact.from_bytes(st.get(oc.output))
            k, n = int(ev.arrays["success"].sum()), len(ev.arrays["success"])
            rows.setdefault(m, {})[ev.meta["task"]] = {"success": k, "trials": n, "ci95": wilson(k, n),
                                                       "closest_xy_m": float(ev.arrays["diag/closest_xy_m"].mean())
                                                       if "diag/closest_xy_m" in ev.arrays else None}
    print(json.dumps({"sets": args.sets, "seconds": round(time.perf_counter() - t0, 1), "results": rows}))


if __name__ == "__main__":
    main()
