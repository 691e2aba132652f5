"""Full-size reproducibility: re-run stored fine-tunes and evaluations, compare them byte for byte.

The tiny-model test (tests/policy/test_reproducible.py) shows bit-identical training; this
checks the same property at the benchmark's size on a store that ran it: for the first
``--n`` demos it re-runs ``finetune.<method>`` and ``evaluate.<method>`` in process from the
stored inputs (same params, same thread count) and compares every array with the stored
artefact. Output: one line per artefact, "identical" or the arrays that differ.

    .venv/bin/python experiments/check_reproducible.py --config configs/benchmark.toml --store .hand/store [--n 1]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/benchmark.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--method", default="hand")
    ap.add_argument("--n", type=int, default=1, help="demos to re-run")
    a = ap.parse_args()

    import numpy as np

    from dags.graph import nodes
    from pipeline.runner import graph_of
    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import status
    from pipeline.stage import STAGES
    from pipeline.task import load_inputs
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false"])
    graph = graph_of(cfg)
    st = open_store(a.store)
    names = [f"finetune.{a.method}", f"evaluate.{a.method}"]
    plan = status(st, cfg, names, graph=graph)
    by_name = nodes(graph)
    bad = 0
    demos = sorted(lid for lid, o in plan.out[names[1]].items() if o.output)[: a.n]
    if not demos:
        raise SystemExit(f"no stored {names[1]} output in {a.store}: run `hand --config {a.config} run {names[1]}` first")
    for lid in demos:
        for name in names:
            spec, _ = plan.spec(by_name[name], lid)
            if spec is None:
                raise SystemExit(f"cannot plan {name} for {lid[:8]}: run the graph first")
            stage = STAGES.get(spec.stage)
            art = stage.run(build(stage.params, spec.params, f"stages.{stage.name}"), load_inputs(st, spec))
            stored = Artefact.from_bytes(st.get(plan.out[name][lid].output))
            diff = [k for k in sorted(set(art.arrays) | set(stored.arrays))
                    if k not in art.arrays or k not in stored.arrays
                    or not np.array_equal(np.asarray(art.arrays[k]), np.asarray(stored.arrays[k]))]
            bad += bool(diff)
            print(f"{name} {plan.label(lid)}: "
                  + ("identical (every array, byte for byte)" if not diff else f"DIFFERENT arrays {diff[:6]}"), flush=True)
    raise SystemExit(1 if bad else 0)


if __name__ == "__main__":
    main()
