"""Tracking frames/s and embedding images/s per backend available offline, on this CPU.

    .venv/bin/python bench/bench_track_embed.py [--frames 150] [--repeat 3] [--no-dinov2] [--smoke]

Input: a simulated play log and a hand demo (``sim.play`` / ``sim.handdemo``, 128 px, JPEG q90
as in the datasets), or a synthetic OpenCV video when the simulator is missing. Rows:
- track ``lk`` (the default: LK + forward-backward check + colour snap) vs its baseline, plain
  pyramidal LK with the forward-backward check only (``snap = "none"``); point stage included;
- track ``cotracker3`` only when HAND_COTRACKER_SRC and HAND_COTRACKER_CKPT name local files;
- embed ``objects`` (the default) and ``layout`` (with its per-frame effector detection) vs layout alone and
  ``dinov2`` with a ViT-B/14 of random weights (speed does not
  depend on the weights; no download), 16 images in one batch at 224 px, on CUDA if present.
The median of ``--repeat`` runs counts; ratios are project / baseline.
"""
from __future__ import annotations

import argparse
import os
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.stages import embed, point, track  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402


def _jpeg(frames: np.ndarray) -> np.ndarray:
    import cv2

    enc = [cv2.imencode(".jpg", f[..., ::-1], [cv2.IMWRITE_JPEG_QUALITY, 90])[1] for f in frames]
    return np.stack([cv2.imdecode(e, cv2.IMREAD_COLOR)[..., ::-1] for e in enc])


def episodes(n_frames: int) -> dict[str, Artefact]:
    try:
        from sim.handdemo import hand_demo
        from sim.play import play_episode

        bundles = {"play": play_episode(seed=7, steps=n_frames, cameras=("external",)),
                   "hand": hand_demo(task="reach_green_block", seed=7)}
        frames = {k: _jpeg(b.frames["external"]) for k, b in bundles.items()}
        src = "sim"
    except Exception as e:  # noqa: BLE001 - the bench still runs without the simulator
        from pipeline.tracking.synthetic import episode

        print(f"(simulator unavailable: {e}; synthetic video instead)")
        frames = {k: episode(k, T=n_frames)[0].arrays["frames/external"] for k in ("play", "hand")}
        src = "synthetic"
    out = {}
    for kind, fr in frames.items():
        out[kind] = Artefact("episode", 1, {"frames/external": fr, "t_ns": np.arange(len(fr), dtype=np.int64)},
                             {"kind": kind, "cameras": ["external"], "log_id": kind, "source": src})
    return out


def timed(fn, repeat: int) -> float:
    ts = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        ts.append(time.perf_counter() - t0)
    return float(np.median(ts))


def bench_track(eps: dict[str, Artefact], repeat: int) -> list[tuple[str, str, float]]:
    rows = []
    variants = {"lk": track.TrackParams(), "lk_plain (baseline)": track.TrackParams(snap="none")}
    src, ckpt = os.environ.get("HAND_COTRACKER_SRC"), os.environ.get("HAND_COTRACKER_CKPT")
    if src and ckpt:
        variants["cotracker3"] = track.TrackParams(backend="cotracker3", cotracker_src=src, cotracker_ckpt=ckpt)
    for kind, ep in eps.items():
        pt = point.run(point.PointParams(), {"episode": ep})
        T = len(ep.arrays["frames/external"])
        rows.append(("point colour (query points/s)", kind, 1.0 / timed(lambda: point.run(point.PointParams(), {"episode": ep}), repeat)))
        for name, p in variants.items():
            rows.append((f"track {name}", kind, T / timed(lambda: track.run(p, {"episode": ep, "point": pt}), repeat)))
    return rows


def bench_embed(eps: dict[str, Artefact], repeat: int, dinov2: bool, vit_layers: int = 12) -> list[tuple[str, str, float]]:
    rows = []
    for kind, e_ in eps.items():
        T = len(e_.arrays["frames/external"])
        rows.append(("embed objects (default)", kind, T / timed(lambda: embed.run(embed.EmbedParams(), {"episode": e_}), repeat)))
        rows.append(("embed layout", kind,
                     T / timed(lambda: embed.run(embed.EmbedParams(backend="layout"), {"episode": e_}), repeat)))
        rows.append(("embed layout, no effector (baseline)", kind,
                     T / timed(lambda: embed.run(embed.EmbedParams(backend="layout", effector_weight=0.0), {"episode": e_}),
                               repeat)))
    ep = eps["play"]
    T = len(ep.arrays["frames/external"])
    if dinov2:
        import torch
        from transformers import Dinov2Config, Dinov2Model

        from pipeline.embedding.dinov2 import Dinov2Embedder

        torch.set_num_threads(max(1, os.cpu_count() or 1))
        vit = Dinov2Model(Dinov2Config(image_size=224, patch_size=14, num_hidden_layers=vit_layers))  # ViT-B/14, random weights
        e = Dinov2Embedder.with_model(embed.EmbedParams(backend="dinov2", batch_size=16), vit)
        n = min(T, 16 if vit_layers == 12 else 2)  # ~1 image/s on 2 CPU cores
        fr = ep.arrays["frames/external"][:n]
        e.embed(fr[:4])  # warm-up
        rows.append((f"embed dinov2 ViT-B/14{'' if vit_layers == 12 else f' ({vit_layers} layers)'} ({e.device})", "play", n / timed(lambda: e.embed(fr), 1)))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--frames", type=int, default=150)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--no-dinov2", action="store_true", help="skip the (slow on CPU) ViT-B/14 row")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (tests/bench/test_smoke.py): "
                    "12 frames, one repeat, a 2-layer ViT for the dinov2 row")
    a = ap.parse_args()
    if a.smoke:
        a.frames, a.repeat = 12, 1
    eps = episodes(a.frames)
    rows = bench_track(eps, a.repeat) + bench_embed(eps, a.repeat, not a.no_dinov2, 2 if a.smoke else 12)
    print(f"{'what':38s} {'log':5s} {'per s':>10s}  (frames: {eps['play'].meta['source']}, "
          f"{len(eps['play'].arrays['frames/external'])} play + {len(eps['hand'].arrays['frames/external'])} hand, 128 px)")
    for name, kind, rate in rows:
        print(f"{name:38s} {kind:5s} {rate:10.1f}")
    base = {k: r for n, k, r in rows if n == "track lk_plain (baseline)"}
    for n, k, r in rows:
        if n == "track lk":
            print(f"ratio track lk / plain LK ({k}): {r / base[k]:.2f}x")
    lay = {k: r for n, k, r in rows if n == "embed layout"}
    d = [r for n, _, r in rows if "dinov2" in n]
    if d:
        print(f"ratio embed layout (play) / dinov2: {lay['play'] / d[0]:.0f}x")
    return 0


if __name__ == "__main__":
    sys.exit(main())
