"""Successes per (method, task) of the evaluate nodes a config has run, without building the whole
policy report (which would also train every other method). For dev comparisons:

    .venv/bin/python experiments/policy_cells.py --store S --config configs/dev_benchmark.toml \
        --set stages.finetune.steps=100 --nodes evaluate.hand evaluate.base evaluate.blind

Prints one JSON line per (node, task): successes, trials, Wilson 95%, the demos' colour bins,
the median closest xy approach (cm). Nodes not run yet are reported as missing, not run.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--config", default="configs/dev_benchmark.toml")
    ap.add_argument("--set", action="append", default=[], metavar="KEY=VALUE", help="config overrides, as `hand --set`")
    ap.add_argument("--nodes", nargs="+", default=["evaluate.hand", "evaluate.base", "evaluate.blind"])
    a = ap.parse_args()

    from pipeline.project import load_project
    from pipeline.runner import status
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from stores import open_store

    cfg, st = load_project(a.config, a.set), open_store(a.store)
    plan = status(st, cfg, a.nodes)
    for node in a.nodes:
        cells: dict[str, dict] = {}
        seen: set[str] = set()
        missing = 0
        for o in plan.out.get(node, {}).values():
            if o.output is None:
                missing += 1
                continue
            if o.output in seen:  # base / blind: one evaluation shared by demos of a task
                continue
            seen.add(o.output)
            ev = Artefact.from_bytes(st.get(o.output))
            c = cells.setdefault(ev.meta["task"], {"successes": 0, "trials": 0, "colours": [], "xy": []})
            c["successes"] += int(ev.meta["successes"])
            c["trials"] += int(ev.meta["trials"])
            c["colours"].append(ev.meta.get("goal_colour_bin"))
            if "diag/closest_xy_m" in ev.arrays:
                c["xy"].extend(np.asarray(ev.arrays["diag/closest_xy_m"]).tolist())
        for task in sorted(cells):
            c = cells[task]
            lo, hi = wilson(c["successes"], c["trials"])
            print(json.dumps({"node": node, "task": task, "successes": c["successes"], "trials": c["trials"],
                              "ci95": [round(lo, 3), round(hi, 3)], "colours": c["colours"],
                              "median_closest_xy_cm": round(float(np.median(c["xy"])) * 100, 2) if c["xy"] else None,
                              "sets": a.set}), flush=True)
        if missing:
            print(json.dumps({"node": node, "missing": missing, "sets": a.set}), flush=True)


if __name__ == "__main__":
    main()
