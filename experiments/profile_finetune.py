"""Where one fine-tune's time goes (the missed `hand adapt` <= 20 s goal of issue 11).

Loads the base policy, the first demo's HAND trainset and its episodes from a store that ran the
graph (`make demo` or `make benchmark`), runs the ``finetune`` stage once under cProfile and
prints the step time and the top functions by cumulative time.

    .venv/bin/python experiments/profile_finetune.py --config configs/demo.toml --store .hand/store [--steps 600]
"""
from __future__ import annotations

import argparse
import cProfile
import pstats
import sys
import time
from dataclasses import replace
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/demo.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--steps", type=int, default=600)
    ap.add_argument("--top", type=int, default=20)
    a = ap.parse_args()

    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages import finetune as FT
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false"])
    st = open_store(a.store)
    plan = status(st, cfg, ["finetune.hand"])
    done = sorted((lid, o) for lid, o in plan.out["trainset.hand"].items() if o.output)
    if not done or not plan.out["pretrain"][DATASET].output:
        raise SystemExit(f"no trainset.hand / pretrain output in {a.store}; run `hand --config {a.config} run finetune.hand`")
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    ts, base = get(done[0][1].output), get(plan.out["pretrain"][DATASET].output)
    eps = {lid: get(plan.out["ingest"][lid].output) for lid in ts.meta["log_ids"]}
    p = replace(FT.FinetuneParams(**cfg.stage_params("finetune")), steps=a.steps)
    prof = cProfile.Profile()
    t0 = time.perf_counter()
    prof.enable()
    art = FT.run(p, {"base": base, "retrieved": ts, "episodes": eps})
    prof.disable()
    total, train = time.perf_counter() - t0, art.meta["train"]
    print(f"finetune: {total:.1f} s in all, {train['seconds']:.1f} s in {train['steps']} steps "
          f"({1e3 * train['seconds'] / train['steps']:.1f} ms a step, batch {p.batch}, {train['samples']} samples, "
          f"{train['threads']} thread(s))")
    pstats.Stats(prof).sort_stats("cumulative").print_stats(a.top)


if __name__ == "__main__":
    main()
