"""Where a pretraining step's time goes: the per-view encoders (convs, keypoints, colour centroids)
against the transformer, forward and backward, at the pretrain stage's default sizes (batch 64, two
64 px views, d_model 128, 3 layers), on one thread. It answers what a cheaper pretraining must cut.

    .venv/bin/python experiments/profile_pretrain_step.py [--steps 10] [--batch 64] [--image-size 64]

Random inputs (the cost does not depend on the pixels); a warm-up step first; medians over ``--steps``.
"""
from __future__ import annotations

import argparse
import statistics
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--batch", type=int, default=64)
    ap.add_argument("--image-size", type=int, default=64)
    a = ap.parse_args()

    import torch

    from pipeline.policy.model import ChunkPolicy
    from pipeline.stages.pretrain import PretrainParams

    torch.set_num_threads(1)
    torch.manual_seed(0)
    p = PretrainParams(image_size=a.image_size)
    cfg = p.policy_config(proprio_dim=2 * 7 + 2, action_dim=4)
    model = ChunkPolicy(cfg)
    frames = torch.randint(0, 256, (a.batch, len(cfg.cameras), a.image_size, a.image_size, 3), dtype=torch.uint8)
    q = torch.randn(a.batch, cfg.proprio_dim)
    y = torch.randn(a.batch, cfg.chunk, cfg.action_dim)
    opt = torch.optim.AdamW(model.parameters(), lr=1e-3)
    parts = {"encoder forward": [], "transformer forward": [], "backward": [], "optimiser": [], "step": []}
    for i in range(a.steps + 1):
        t0 = time.perf_counter()
        obs = model.obs_tokens(frames, q)
        t1 = time.perf_counter()
        loss = torch.nn.functional.l1_loss(model.act(obs), y)
        t2 = time.perf_counter()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        t3 = time.perf_counter()
        opt.step()
        t4 = time.perf_counter()
        if i:  # the first step warms up
            for k, v in zip(parts, (t1 - t0, t2 - t1, t3 - t2, t4 - t3, t4 - t0)):
                parts[k].append(v)
    # the backward split: the transformer's alone, on detached observation tokens
    tb = []
    for _ in range(a.steps):
        obs = model.obs_tokens(frames, q).detach().requires_grad_(False)
        loss = torch.nn.functional.l1_loss(model.act(obs), y)
        t0 = time.perf_counter()
        loss.backward()
        tb.append(time.perf_counter() - t0)
    med = {k: statistics.median(v) * 1000 for k, v in parts.items()}
    print(f"pretrain step at batch {a.batch}, {len(cfg.cameras)} views of {a.image_size} px, 1 thread "
          f"(median of {a.steps}, ms):")
    for k, v in med.items():
        print(f"  {k:20s} {v:8.1f}  ({100 * v / med['step']:.0f}% of the step)" if k != "step" else f"  {k:20s} {v:8.1f}")
    tbm = statistics.median(tb) * 1000
    print(f"  of the backward: the transformer's {tbm:.1f} ms, so the encoders' about {med['backward'] - tbm:.1f} ms")
    enc = med["encoder forward"] + med["backward"] - tbm
    print(f"  encoders (forward + backward): {enc:.1f} ms = {100 * enc / med['step']:.0f}% of the step")


if __name__ == "__main__":
    main()
