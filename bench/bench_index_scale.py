"""Retrieval at scale: query latency on a synthetic index of 1M transitions, and appending one log.

Not a timed test (`make bench` runs it). One core. Prints, side by side:

1. **Query latency** (hand paths -> retrieved set, the ``retrieve`` stage's ``run``) at 1M indexed
   transitions, for the paper's settings (M = 100, no warps, no re-ranking, raw paths) and for the
   configs/demo.toml settings (M = 1000 re-ranked, 3 view warps, paths resampled at index time),
   with the index already open (a process that answers queries keeps it). Goal <= 50 ms. Opening
   the index (concatenating the parts) is printed on its own line: a retrieve task pays it once.
   The demo settings are also timed with query-time resampling (``index_part resample_step = 0``,
   the old path), as the baseline the index-time resampling is measured against.
2. **Appending one play log** to an index of N transitions, N in {12k, 100k, 1M, 10M}: the
   per-log ``index_part`` stage (the new log only) and the ``index`` stage's manifest plus what
   the runner does with its output (serialise, sha256). Goal < 1 s, not growing with N. The old
   layout's cost -- one artefact holding every part's arrays, packed, serialised, hashed -- is
   printed beside it for N <= 1M (``--no-baseline`` skips it).

The index is built from ~60 synthetic play logs (``pipeline.retrieval.synthetic``), repeated
under new log ids until it holds N transitions, with 76-d frame embeddings (the ``objects``
embedder's width).

    .venv/bin/python bench/bench_index_scale.py [--transitions 1000000] [--quick] [--no-baseline] [--smoke]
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

from pipeline.retrieval import index as IX  # noqa: E402
from pipeline.retrieval import synthetic as S  # noqa: E402
from pipeline.stages import index as I  # noqa: E402
from pipeline.stages import retrieve as R  # noqa: E402

DIM = 76  # objects embedder: 2 scales x (2 x 18 hue bins + white) + 2
DEMO_TOML = {"m": 1000, "rerank": 0.35, "warp_y_scale": (0.6, 1.0, 1.6), "warp_penalty": 0.3, "first_weight": 0.0,
             "contact_weight": 1.0, "touch_weight": 8.0, "tip_gate": 0.2}
TOUCH_DIM = 74  # the touch stage's width: the wide and the tip window's objects colour bins (2 x 37)


def touch_of(paths, rng):
    """A stand-in for the touch stage's artefact (the synthetic logs have no frames): random histograms."""
    from schemas.layouts import TOUCH

    n = len(paths.arrays["bounds"])
    h = rng.random((n, TOUCH_DIM)).astype(np.float32)
    return TOUCH.artefact({"hist": h, "contact": np.zeros(n, np.int64), "xy_px": np.zeros((n, 2), np.float32)},
                          {"sigma_px": 10.0, "camera": "external", "dim": TOUCH_DIM, "kind": "play", "tip_weight": 4.0})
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


def packed_baseline(parts: dict) -> bytes:
    """The old single-artefact index: every part's arrays concatenated into one artefact."""
    from schemas.artefact import Artefact

    ids = sorted(parts)
    arrays = {k: np.concatenate([parts[i].arrays[k] for i in ids]) for k in
              ("rel_xy", "bounds", "emb_first", "emb_last", "frame_emb")}
    return Artefact("index", 1, arrays, {"log_ids": ids}).to_bytes()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--transitions", type=int, default=1_000_000)
    ap.add_argument("--quick", action="store_true", help="fewer repetitions")
    ap.add_argument("--no-baseline", action="store_true", help="skip the old packed index's append cost")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (tests/bench/test_smoke.py)")
    a = ap.parse_args()
    if a.smoke:
        a.transitions, a.quick = 5000, True
    reps = 1 if a.smoke else 2 if a.quick else 5
    rng = np.random.default_rng(3)
    logs = [S.play_log(rng, 30, dim=DIM) for _ in range(6 if a.smoke else 60)]
    demo = S.hand_demo(rng, (3, 1, 2), dim=DIM)
    inputs = {"paths": demo[0], "embed": demo[1], "segment": demo[2], "touch": touch_of(demo[0], rng)}
    touches = [touch_of(p, rng) for p, _, _, _ in logs]
    templates = {}
    for step in (0.02, 0.0):
        templates[step] = [I.run_part(I.IndexPartParams(resample_step=step), {"paths": p, "embed": e, "touch": t})
                           for (p, e, _, _), t in zip(logs, touches)]
    parts = parts_for(a.transitions, templates[0.02])
    index = I.in_memory(parts)
    n_trans = sum(len(t.arrays["rel_xy"]) for t in parts.values())
    t0 = time.perf_counter()
    view = IX.open_index(index, parts)
    t_open = time.perf_counter() - t0
    print(f"[query] index: {view.n_segments} segments, {n_trans} transitions in {len(parts)} parts, "
          f"{DIM}-d embeddings; demo: 3 sub-trajectories; one core")
    print(f"[query] opening the index (concatenating {len(parts)} parts, once per retrieve task): {t_open * 1e3:.1f} ms")
    times = {}
    for name, over in (("paper (M=100)", PAPER), ("configs/demo.toml", DEMO_TOML),
                       ("demo.toml, no tip gate", {**DEMO_TOML, "tip_gate": 0.0})):
        p = R.RetrieveParams(**over)
        times[name] = best_of(lambda: R.run(p, {**inputs, "index": index, "parts": parts}), reps)
        print(f"[query] {name:<22} {times[name] * 1e3:7.1f} ms (goal <= 50 ms)")
    t = times["configs/demo.toml"]
    raw_parts = parts_for(a.transitions, templates[0.0])
    raw_index = I.in_memory(raw_parts)
    p = R.RetrieveParams(**DEMO_TOML)
    t_raw = best_of(lambda: R.run(p, {**inputs, "index": raw_index, "parts": raw_parts}), reps)
    print(f"[query] configs/demo.toml, resampled at query time (baseline) {t_raw * 1e3:7.1f} ms; "
          f"index-time resampling is {t_raw / t:.2f}x faster")
    del index, view, raw_parts, raw_index
    IX.forget_open()

    new_paths, new_embed, _, _ = S.play_log(rng, 30, dim=DIM)
    for n in (a.transitions, 10 * a.transitions) if a.smoke else (12_000, 100_000, a.transitions, 10 * a.transitions):
        ids = {lid: hashlib.sha256(lid.encode()).hexdigest() for lid in parts_for(n, templates[0.02])}
        t_part = best_of(lambda: I.run_part(I.IndexPartParams(), {"paths": new_paths, "embed": new_embed}), reps)
        new = I.run_part(I.IndexPartParams(), {"paths": new_paths, "embed": new_embed})
        new_id = hashlib.sha256(new.to_bytes()).hexdigest()

        def manifest_and_store():
            art = I.run(I.IndexParams(), {"parts": {**ids, "zz_new": new_id}})
            hashlib.sha256(art.to_bytes()).hexdigest()

        t_man = best_of(manifest_and_store, reps)
        line = (f"[append] N = {n:>10,d} ({len(ids)} logs): index_part {t_part * 1e3:6.1f} ms (the new log only), "
                f"index manifest + serialise + hash {t_man * 1e3:7.1f} ms, total {(t_part + t_man):.3f} s (goal < 1 s)")
        if not a.no_baseline and n <= a.transitions:
            old = {**parts_for(n, templates[0.02]), "zz_new": new}
            t_old = best_of(lambda: hashlib.sha256(packed_baseline(old)).hexdigest(), max(reps // 2, 1))
            line += f"; old packed index {t_old:.2f} s ({t_old / (t_part + t_man):.0f}x)"
        print(line, flush=True)


if __name__ == "__main__":
    main()
