"""Retrieval settings for the affordances world, on its dev demos: precision@25 of HAND per grouped
task under [stages.retrieve] overrides, beside configs/affordances.toml's (the kitchen's) settings.

    .venv/bin/python experiments/affordances_retrieval_grid.py [--config configs/affordances.toml] \
        [--store .hand/store] [--grid "contact_weight=3" "rerank=0.7" ...]

Each grid entry is one run of ``retrieve.hand`` (cached per setting) over the config's standard
demos and probes (dev demo seeds 1000-1002, or those ``--set`` names: precision per task is their mean); ground truth scores it. The first row is the config as it is.
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

DEFAULT_GRID = ("contact_weight=0", "contact_weight=3", "rerank=0", "rerank=0.7", "touch_weight=2", "touch_weight=16")


def main() -> None:
    from experiments._dev_store import dev_parser

    ap = dev_parser(__doc__, "configs/affordances.toml")
    ap.add_argument("--grid", nargs="*", default=list(DEFAULT_GRID), help="KEY=VALUE[,KEY=VALUE] of [stages.retrieve], or a dotted key (stages.touch.moved_sigma_px=4)")
    ap.add_argument("--k", type=int, default=25)
    ap.add_argument("--spread", action="store_true", help="each cell as mean/min over the demos")
    a = ap.parse_args()

    import numpy as np

    from pipeline.project import load_project
    from pipeline.retrieval.labels import task_ids, window_label
    from pipeline.runner import run
    from schemas.artefact import Artefact
    from sim.tasks import GROUPED_TASKS
    from stores import open_store

    st = open_store(a.store)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    gts: dict = {}
    print(f"{'setting':32s} " + " ".join(f"{t[:14]:>14s}" for t in GROUPED_TASKS) + "   mean", flush=True)
    for entry in ["(config)"] + a.grid:
        sets = [] if entry == "(config)" else [kv if "." in kv.split("=")[0] else f"stages.retrieve.{kv}"
                                                for kv in entry.split(",")]
        cfg = load_project(a.config, ["run.viz=false", *a.set] + sets)
        plan = run(st, cfg, ["retrieve.hand", "groundtruth"], echo=lambda m: None)
        per: dict[str, list[int]] = {}
        for lg in {x.log_id: x for x in plan.logs["demo"] + plan.logs.get("probe", [])}.values():  # seeds 1000-1002, once each
            r = get(plan.out["retrieve.hand"][lg.log_id].output)
            task = r.meta["task"]
            ids, li = r.meta["log_ids"], r.arrays["log_index"].astype(int)
            win, order = r.arrays["window"].reshape(-1, 2), np.argsort(-r.arrays["weight"], kind="stable")[:a.k]
            hits = 0
            for j in order:
                lid = ids[li[j]]
                if lid not in gts:
                    gts[lid] = get(plan.out["groundtruth"][lid].output)
                g = gts[lid]
                hits += window_label(task_ids(g), list(g.meta["labels"]), int(win[j, 0]), int(win[j, 1])) == task
            per.setdefault(task, []).append(hits)
        row = [float(np.mean(per[t])) if t in per else float("nan") for t in GROUPED_TASKS]
        cells = [f"{v:.1f}/{min(per[t])}" if a.spread and t in per else f"{v:.1f}" for v, t in zip(row, GROUPED_TASKS)]
        print(f"{entry:32s} " + " ".join(f"{c:>14s}" for c in cells) + f"   {np.nanmean(row):.1f}", flush=True)


if __name__ == "__main__":
    main()
