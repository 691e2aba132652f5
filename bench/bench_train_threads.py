"""Training step time of the default policy at 1 and 2 torch threads on this machine (as loaded now).

    .venv/bin/python bench/bench_train_threads.py [steps] [--smoke]   (--smoke: 1 step, batch 8)

On a shared, oversubscribed CPU OpenMP threads wait on each other; this shows whether the
``threads`` param (pretrain default 2) pays off here. Prints seconds per step and the ratio.
"""
import sys
import time
from pathlib import Path

import numpy as np
import torch

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.policy.config import PolicyConfig  # noqa: E402
from pipeline.policy.data import Normaliser, Samples, norm_stats  # noqa: E402
from pipeline.policy.model import ChunkPolicy  # noqa: E402
from pipeline.policy.train import TrainSpec, train  # noqa: E402

smoke = "--smoke" in sys.argv[1:]
args = [a for a in sys.argv[1:] if a != "--smoke"]
steps = 1 if smoke else int(args[0]) if args else 10
batch = 8 if smoke else 64
rng = np.random.default_rng(0)
n = 64 if smoke else 512
cfg = PolicyConfig(proprio_dim=16, action_dim=4, kp_norm=True, colour_keypoints=True,
                   proprio_keys=("joint_pos_rad", "joint_vel_rad_s"))
data = Samples(rng.integers(0, 255, (n, 2, 64, 64, 3), dtype=np.uint8), rng.normal(size=(n, 16)).astype(np.float32),
               rng.normal(size=(n, 5, 4)).astype(np.float32), np.ones((n, 5), bool), np.ones(n, np.float32))
norm = Normaliser(norm_stats(data))
out = {}
for threads in (1, 2):
    torch.manual_seed(0)
    m = ChunkPolicy(cfg)
    t0 = time.perf_counter()
    train(m, list(m.parameters()), data, norm, TrainSpec(steps=steps, max_seconds=0, batch=batch, lr=1e-3, weight_decay=1e-3,
          warmup_frac=0.1, grad_clip=1.0, seed=0, augment_px=4, threads=threads))
    out[threads] = (time.perf_counter() - t0) / steps
    print(f"threads {threads}: {out[threads]:.3f} s/step", flush=True)
print(f"2 threads / 1 thread: {out[2] / out[1]:.2f}x the time per step")
