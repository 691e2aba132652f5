"""Where the time of one retrieval query goes at 1M indexed transitions (configs/demo.toml settings).

A diagnostic for the missed 50 ms latency goal (bench/bench_index_scale.py measures the goal):
cProfile over three queries on the same synthetic index as that benchmark, sorted by cumulative time.

    .venv/bin/python experiments/diag_query_profile.py [--transitions 1000000]
"""
from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import cProfile  # noqa: E402
import pstats  # noqa: E402
import sys  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "bench"))  # bench_index_scale's synthetic index

import bench_index_scale as B  # noqa: E402
from pipeline.retrieval import synthetic as S  # noqa: E402
from pipeline.stages import index as I  # noqa: E402
from pipeline.stages import retrieve as R  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--transitions", type=int, default=1_000_000)
    a = ap.parse_args()
    rng = np.random.default_rng(3)
    logs = [S.play_log(rng, 30, dim=B.DIM) for _ in range(60)]
    templates = [I.run_part(I.IndexPartParams(), {"paths": p, "embed": e, "touch": B.touch_of(p, rng)})
                 for p, e, _, _ in logs]
    demo = S.hand_demo(rng, (3, 1, 2), dim=B.DIM)
    inputs = {"paths": demo[0], "embed": demo[1], "segment": demo[2], "touch": B.touch_of(demo[0], rng)}
    parts = B.parts_for(a.transitions, templates)
    index = I.in_memory(parts)
    p = R.RetrieveParams(**B.DEMO_TOML)
    R.run(p, {**inputs, "index": index, "parts": parts})  # warm-up: numba compilation
    prof = cProfile.Profile()
    prof.enable()
    for _ in range(3):
        R.run(p, {**inputs, "index": index, "parts": parts})
    prof.disable()
    pstats.Stats(prof).sort_stats("cumulative").print_stats(15)


if __name__ == "__main__":
    main()
