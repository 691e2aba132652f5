"""S-DTW engine and retrieval latency, on one core (not a timed test; `make bench` runs it).

Prints, side by side in one run:
  1. d = 2 (relative paths): DP cells/s of the packed numba kernel (goal >= 1.0 G cells/s);
  2. dtaidistance's subsequence alignment called once per reference, same query and references
     (all of them; --quick: 300), and the full-API ratio: our ``subsequence_dtw`` on the same
     list of arrays vs the library (goal >= 100x); the kernel-only ratio is printed for reference;
  3. d = 384 (STRAP): cells/s with the matrix-multiply local cost;
  4. query latency: hand-demo paths -> retrieved set on an index of ~50k play transitions
     (goal <= 50 ms, the demo's frame embeddings are given: embedding is excluded).

    .venv/bin/python bench/bench_sdtw.py [--transitions 50000] [--quick] [--smoke]
"""
from __future__ import annotations

import os

os.environ.setdefault("NUMBA_NUM_THREADS", "1")  # the one-core figure (set before numba loads)
os.environ.setdefault("OMP_NUM_THREADS", "1")  # BLAS for the d = 384 matmul
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("MKL_NUM_THREADS", "1")

import argparse  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.retrieval import subsequence_dtw  # noqa: E402
from pipeline.retrieval.sdtw import flatten, align_ranges  # noqa: E402


def best_of(fn, reps: int, clock=time.perf_counter) -> float:
    fn()  # warm-up (and numba compile / cache load)
    ts = []
    for _ in range(reps):
        t0 = clock()
        fn()
        ts.append(clock() - t0)
    return min(ts)


# The d = 2 rates and ratios use this process's CPU time: one thread each side, so it equals wall
# time on an idle core, and other processes on a shared machine do not move the ratio much.
CPU = time.process_time


def engine(n_trans: int, H: int, reps: int, lib_refs: int) -> None:
    rng = np.random.default_rng(0)
    lens = rng.integers(20, 60, n_trans // 40 + 1)
    refs = [rng.normal(0, 0.02, (int(n), 2)).astype(np.float32) for n in lens]
    q = rng.normal(0, 0.02, (H, 2)).astype(np.float32)
    data, off = flatten(refs, 2)
    cells = H * int(lens.sum())
    t = best_of(lambda: align_ranges(q, data, off[:-1], off[1:]), reps, CPU)
    ours = cells / t
    print(f"[d=2]   {len(refs)} references, {int(lens.sum())} steps, H={H}: {t * 1e3:.2f} ms, "
          f"{ours / 1e9:.2f} G cells/s  (goal >= 1.0 G)")
    t_api = best_of(lambda: subsequence_dtw(q, refs, starts=25), reps, CPU)
    print(f"[d=2]   full API (list of arrays in, starts for the top 25): {t_api * 1e3:.2f} ms, "
          f"{cells / t_api / 1e9:.2f} G cells/s")
    try:
        from dtaidistance.subsequence.dtw import subsequence_alignment
    except ImportError:
        print("[d=2]   dtaidistance not installed: pip install -e '.[test]' for the library comparison")
        return
    sub = refs[:lib_refs]
    q64 = q.astype(np.float64)
    sub64 = [r.astype(np.float64) for r in sub]
    sub_cells = H * sum(len(r) for r in sub)

    def lib():
        for r in sub64:  # one library call per reference, as a user would write it
            sa = subsequence_alignment(q64, r, penalty=0.0, use_c=True)
            sa.best_match(minlength=1)

    t_lib = best_of(lib, reps, CPU)  # best of several, like ours: load on a shared machine only slows a run
    lib_rate = sub_cells / t_lib
    ours_sub = sub_cells / best_of(lambda: subsequence_dtw(q, sub, starts=25), reps, CPU)
    print(f"[d=2]   dtaidistance subsequence_alignment (C) per reference, {len(sub)} references: "
          f"{lib_rate / 1e6:.2f} M cells/s")
    # The headline compares like with like: our public API and the library's, on the same inputs.
    print(f"[d=2]   same {len(sub)} references through our full API (subsequence_dtw): {ours_sub / 1e9:.2f} G "
          f"cells/s -> full-API ratio {ours_sub / lib_rate:.0f}x dtaidistance (goal >= 100x)")
    print(f"[d=2]   (kernel only, align_ranges on packed arrays, vs the same library calls: "
          f"{ours / lib_rate:.0f}x; not a like-for-like figure)")


def wide(n_frames: int, H: int, reps: int, d: int = 384) -> None:
    rng = np.random.default_rng(1)
    lens = rng.integers(20, 60, n_frames // 40 + 1)
    data = rng.normal(size=(int(lens.sum()), d)).astype(np.float32)
    off = np.concatenate([[0], np.cumsum(lens)]).astype(np.int64)
    q = rng.normal(size=(H, d)).astype(np.float32)
    t = best_of(lambda: align_ranges(q, data, off[:-1], off[1:], local_cost="matmul"), reps)
    print(f"[d={d}] {len(lens)} references, {int(lens.sum())} frames, H={H}: {t * 1e3:.1f} ms, "
          f"{H * lens.sum() / t / 1e6:.0f} M cells/s (matmul local cost, clamped)")


def latency(n_trans: int, reps: int, dim: int) -> None:
    from pipeline.retrieval import index as IX
    from pipeline.retrieval import synthetic as S
    from pipeline.stages import index as I
    from pipeline.stages import retrieve as R

    rng = np.random.default_rng(2)
    parts, total = {}, 0
    while total < n_trans:
        paths, embed, _, _ = S.play_log(rng, 30, dim=dim)
        parts[f"log{len(parts):04d}"] = I.run_part(I.IndexPartParams(), {"paths": paths, "embed": embed})
        total += len(paths.arrays["rel_xy"])
    index = I.in_memory(parts)  # a manifest of the parts; the view concatenates them once
    view = IX.open_index(index, parts)
    demo = S.hand_demo(rng, (3, 1, 2), dim=dim)  # three sub-trajectories
    inputs = {"paths": demo[0], "embed": demo[1], "segment": demo[2], "index": index, "parts": parts}
    print(f"[query] index: {len(parts)} play logs, {view.n_segments} segments, "
          f"{total} transitions, embeddings {dim}-d; demo: 3 sub-trajectories")
    for method, goal in (("hand", " (goal <= 50 ms)"), ("hand_no_vf", ""), ("strap", "")):
        p = R.RetrieveParams(method=method)
        t = best_of(lambda: R.run(p, inputs), reps)
        print(f"[query] {method:<10} hand paths -> retrieved set (K={p.k}, M={p.m}): {t * 1e3:.1f} ms{goal}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--transitions", type=int, default=50_000)
    ap.add_argument("--query-len", type=int, default=30, help="H, hand sub-trajectory steps")
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (tests/bench/test_smoke.py)")
    a = ap.parse_args()
    if a.smoke:
        a.transitions, a.quick = 3000, True
    reps = 2 if a.quick else 5
    print(f"numba threads: {os.environ['NUMBA_NUM_THREADS']} (one core); d=2 figures in CPU time, the rest wall time")
    engine(a.transitions, a.query_len, reps, lib_refs=300 if a.quick else 10**9)
    wide(a.transitions, a.query_len, max(reps // 2, 1))
    latency(a.transitions, reps, dim=384)


if __name__ == "__main__":
    main()
