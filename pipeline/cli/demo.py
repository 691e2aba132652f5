"""`hand demo`: the main job on the embedded simulated world, end to end.

world -> play logs + hand demos (generated where missing) -> every stage -> pretrain ->
retrieval tables -> fine-tune -> evaluation table. Cached like every run: a second `hand demo`
with nothing changed does no work.
"""
from __future__ import annotations

import json
import sys
import time
from pathlib import Path

from pipeline.cli.common import add_dataset_flags, project, store

REPORTS = ("tracking", "retrieval", "policy")


def add(sub) -> None:
    p = sub.add_parser("demo", help="the main job: simulate data, run every stage, print the tables",
                       description="Generate the simulated play logs and hand demos named by [sim] and "
                       "[dataset] (only those missing), run the whole graph, print the tracking, retrieval "
                       "and policy tables. Sizes come from the config (configs/demo.toml).")
    p.add_argument("--no-generate", action="store_true", help="use the logs already in the dataset folders")
    p.add_argument("--out", default="reports", help="folder for the report tables and plots, and sim_data.json")
    p.add_argument("--json", action="store_true", help="print the simulated-data summary as JSON, not as a table")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def generate(cfg, jobs: int, out: Path, as_json: bool = False) -> None:
    play = cfg.resolve(cfg.dataset.play[0])
    demo = cfg.resolve(cfg.dataset.demo[0]) if cfg.dataset.demo else None
    probe = cfg.resolve(cfg.dataset.probe[0]) if cfg.dataset.probe else None
    from pipeline.cli.output import job_bar, sim_table
    from sim.dataset import ensure_demo_data

    t0 = time.perf_counter()
    summary = ensure_demo_data(dict(cfg.sim), play, demo, probe, jobs=jobs,
                               progress=job_bar("simulating logs", "log", cfg.run.progress))
    out.mkdir(parents=True, exist_ok=True)
    (out / "sim_data.json").write_text(json.dumps(summary, indent=1, default=str))
    if as_json:
        print(json.dumps(summary, default=str), flush=True)
        return
    print(f"simulated data ready in {time.perf_counter() - t0:.1f} s (details: {out / 'sim_data.json'})\n"
          f"{sim_table(summary)}\n", flush=True)


def main(args) -> int:
    from pipeline.runner import DATASET, failed, run
    from schemas.artefact import Artefact

    t0 = time.perf_counter()
    cfg = project(args)
    out = Path(args.out)
    if not args.no_generate:
        generate(cfg, cfg.run.jobs, out, args.json)
    st = store(args)
    plan = run(st, cfg, [], echo=lambda m: print(m, flush=True))
    out.mkdir(parents=True, exist_ok=True)
    for name in REPORTS:
        oc = plan.out.get(f"report_{name}", {}).get(DATASET)
        if oc is None or oc.output is None:
            print(f"\n## {name}: not available ({oc.state if oc else 'not planned'})")
            continue
        art = Artefact.from_bytes(st.get(oc.output))
        (out / f"{name}.json").write_text(json.dumps(art.meta["json"], indent=1))
        (out / f"{name}.md").write_text(art.meta["markdown"])
        if "png" in art.arrays:
            (out / f"{name}.png").write_bytes(art.arrays["png"].tobytes())
        print(f"\n## {name}\n{art.meta['markdown']}")
    bad = failed(plan)
    print(f"\ndemo finished in {time.perf_counter() - t0:.1f} s; reports in {out}/", flush=True)
    if bad:
        print(f"{len(bad)} task(s) failed; see `hand status`", file=sys.stderr)
        return 1
    return 0
