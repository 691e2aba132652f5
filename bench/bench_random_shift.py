"""Pretraining step time with the numpy random shift against the padded float crop it replaced.

    .venv/bin/python bench/bench_random_shift.py [steps] [--smoke]   (--smoke: 1 step, batch 8)

The default policy (64 px, both views, batch 64), one torch thread, shift augmentation 4 px, on
random frames; the same spec trained twice, once per shift implementation (which give the same
bits, ``tests/policy/test_train.py``). Prints seconds per step and the ratio. Not a timed test.
"""
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pipeline.policy.train as T  # noqa: E402
from pipeline.policy.config import PolicyConfig  # noqa: E402
from pipeline.policy.data import Normaliser, Samples, norm_stats  # noqa: E402
from pipeline.policy.model import ChunkPolicy  # noqa: E402
from pipeline.policy.shift_reference import padded_float_crop as padded_crop  # noqa: E402 (the former implementation)


def main() -> None:
    smoke = "--smoke" in sys.argv[1:]
    args = [a for a in sys.argv[1:] if a != "--smoke"]
    steps = 1 if smoke else int(args[0]) if args else 30
    batch = 8 if smoke else 64
    rng = np.random.default_rng(0)
    n = 64 if smoke else 512
    cfg = PolicyConfig(proprio_dim=16, action_dim=4, kp_norm=True, colour_keypoints=True,
                       proprio_keys=("joint_pos_rad", "joint_vel_rad_s"))
    data = Samples(rng.integers(0, 255, (n, 2, 64, 64, 3), dtype=np.uint8),
                   rng.normal(size=(n, 16)).astype(np.float32), rng.normal(size=(n, 5, 4)).astype(np.float32),
                   np.ones((n, 5), bool), np.ones(n, np.float32))
    norm = Normaliser(norm_stats(data))
    spec = T.TrainSpec(steps=steps, max_seconds=0.0, batch=batch, lr=1e-3, weight_decay=1e-3, warmup_frac=0.1,
                       grad_clip=1.0, seed=0, augment_px=4, threads=1)
    new, out = T.random_shift, {}
    for name, fn in (("padded float crop (baseline)", padded_crop), ("numpy pad and crop", new)):
        T.random_shift = fn
        torch.manual_seed(0)
        model = ChunkPolicy(cfg)
        t0 = time.perf_counter()
        T.train(model, list(model.parameters()), data, norm, spec)
        out[name] = (time.perf_counter() - t0) / steps
        print(f"{name:30s} {out[name]:.3f} s/step", flush=True)
    T.random_shift = new
    base, ours = out["padded float crop (baseline)"], out["numpy pad and crop"]
    print(f"ratio: {base / ours:.3f}x faster per pretraining step ({steps} steps each, one thread)")


if __name__ == "__main__":
    main()
