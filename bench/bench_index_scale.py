"""Retrieval at scale: query latency on a synthetic index of 1M transitions, and appending one log.

Not a timed test (`make bench` runs it). One core. Prints, side by side:

1. **Query latency** (hand paths -> retrieved set, the ``retrieve`` stage's ``run``) at 1M indexed
   transitions, for the paper's settings (M = 100, no warps, no re-ranking) and for the
   configs/demo.toml settings (M = 1000 re-ranked, 3 view warps). Goal <= 50 ms.
2. **Appending one play log** to an index of N transitions, N in {12k, 100k, 1M}: the per-log
   ``index_part`` stage (the new log only) and the ``index`` stage's pack plus what the runner
   does with its output (serialise, sha256). Goal < 1 s, not growing with N.

The index is built from ~60 synthetic play logs (``pipeline.retrieval.synthetic``), repeated
under new log ids until it holds N transitions (the pack does not look at content), with 76-d
frame embeddings (the ``objects`` embedder's width).

    .venv/bin/python bench/bench_index_scale.py [--transitions 1000000] [--quick]
"""
from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import hashlib  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.retrieval import synthetic as S  # noqa: E402
from pipeline.stages import index as I  # noqa: E402
from pipeline.stages import retrieve as R  # noqa: E402

DIM = 76  # objects embedder: 2 scales x (2 x 18 hue bins + white) + 2
DEMO_TOML = {"m": 1000, "rerank": 0.35, "warp_y_scale": (0.6, 1.0, 1.6), "warp_penalty": 0.3, "first_weight": 0.0}
PAPER = {"m": 100, "resample_step": 0.0}


def best_of(fn, reps: int) -> float:
    fn()
    ts = []
    for _ in range(reps):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return min(ts)


def parts_for(n_trans: int, templates: list) -> dict:
    parts, total = {}, 0
    while total < n_trans:
        t = templates[len(parts) % len(templates)]
        parts[f"log{len(parts):06d}"] = t
        total += len(t.arrays["rel_xy"])
    return parts


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--transitions", type=int, default=1_000_000)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    a = ap.parse_args()
    reps = 2 if a.quick else 5
    rng = np.random.default_rng(3)
    logs = [S.play_log(rng, 30, dim=DIM) for _ in range(60)]
    templates = [I.run_part(I.IndexPartParams(), {"paths": p, "embed": e}) for p, e, _, _ in logs]
    demo = S.hand_demo(rng, (3, 1, 2), dim=DIM)
    inputs = {"paths": demo[0], "embed": demo[1], "segment": demo[2]}

    index = I.run(I.IndexParams(), {"parts": parts_for(a.transitions, templates)})
    print(f"[query] index: {index.meta['n_segments']} segments, {index.meta['n_transitions']} transitions, "
          f"{DIM}-d embeddings; demo: 3 sub-trajectories; one core")
    for name, over in (("paper (M=100)", PAPER), ("configs/demo.toml", DEMO_TOML)):
        p = R.RetrieveParams(**over)
        t = best_of(lambda: R.run(p, {**inputs, "index": index}), reps)
        print(f"[query] {name:<18} {t * 1e3:7.1f} ms (goal <= 50 ms)")
    del index

    new_paths, new_embed, _, _ = S.play_log(rng, 30, dim=DIM)
    for n in (12_000, 100_000, a.transitions):
        parts = parts_for(n, templates)
        t_part = best_of(lambda: I.run_part(I.IndexPartParams(), {"paths": new_paths, "embed": new_embed}), reps)
        new = I.run_part(I.IndexPartParams(), {"paths": new_paths, "embed": new_embed})

        def pack_and_store():
            art = I.run(I.IndexParams(), {"parts": {**parts, "zz_new": new}})
            hashlib.sha256(art.to_bytes()).hexdigest()

        t_pack = best_of(pack_and_store, max(reps // 2, 1))
        print(f"[append] N = {n:>9,d}: index_part {t_part * 1e3:6.1f} ms (the new log only), "
              f"index pack + serialise + hash {t_pack * 1e3:8.1f} ms, total {(t_part + t_pack):.2f} s (goal < 1 s)")


if __name__ == "__main__":
    main()
