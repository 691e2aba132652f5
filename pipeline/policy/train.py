"""The training loop shared by pretraining and fine-tuning.

AdamW, linear warm-up then cosine decay, grad-norm clip, per-sample loss weights. The budget is
``steps`` and the schedule depends on the step alone, never on elapsed time. ``max_seconds`` is
only a guard: a run that passes it stops there, and the summary says so (``ended_by`` =
"max_seconds", ``capped`` = True) so the artefact and the report can flag a time-dependent result.
Every draw is seeded (data order, augmentation, dropout, init), and the run uses exactly
``threads`` torch threads (CPU kernels split reductions by thread count), so the same data, spec
and thread count give bit-identical weights on one machine.
The loss is L1 on normalised actions, masked past episode ends: (1/B) sum_i w_i L_i.
"""
from __future__ import annotations

import math
import time
from contextlib import contextmanager
from dataclasses import dataclass

import numpy as np
import torch
import torch.nn.functional as F

from pipeline.policy.config import TrainSpec  # noqa: F401 - the loop's spec, a config
from pipeline.policy.data import Normaliser, Samples
from pipeline.policy.model import ChunkPolicy
from pipeline.policy.optim import AdamW




def device() -> torch.device:
    return torch.device("cuda" if torch.cuda.is_available() else "cpu")


def lr_factor(progress: float, warmup_frac: float) -> float:
    """progress in [0, 1] -> multiplier: linear warm-up to 1, then cosine to 0."""
    if progress < warmup_frac:
        return max(progress / warmup_frac, 1e-3)
    p = (progress - warmup_frac) / max(1.0 - warmup_frac, 1e-9)
    return 0.5 * (1.0 + math.cos(math.pi * min(p, 1.0)))


def random_shift(x: torch.Tensor, pad: int, gen: torch.Generator) -> torch.Tensor:
    """(B, V, S, S, 3) uint8 on the CPU -> same shape, each view shifted by up to +-pad px (edge padded).

    The views are edge-padded and cropped in uint8 with numpy: the bits of a replicate-padded float
    copy cropped and rounded back, at a fraction of the cost (``tests/policy/test_train.py``). The
    result is laid out channels-first in memory (a (BV, 3, S, S) array seen as (B, V, S, S, 3)), as
    that float copy was: the convolutions pick their kernels by memory layout, so another layout
    would train a base with other bits."""
    b, v, s = x.shape[:3]
    off = torch.randint(0, 2 * pad + 1, (b * v, 2), generator=gen)  # (BV, 2) crop offsets in the padded view
    chw = x.reshape(b * v, s, s, 3).numpy().transpose(0, 3, 1, 2)  # (BV, 3, S, S) view
    padded = np.pad(chw, ((0, 0), (0, 0), (pad, pad), (pad, pad)), mode="edge")  # (BV, 3, S + 2 pad, S + 2 pad)
    out = np.stack([padded[i, :, r:r + s, c:c + s] for i, (r, c) in enumerate(off.tolist())])  # (BV, 3, S, S)
    return torch.from_numpy(out).permute(0, 2, 3, 1).reshape(x.shape)


@contextmanager
def torch_threads(n: int):
    """Run the block with exactly ``n`` torch CPU threads, then restore the count it found."""
    before = torch.get_num_threads()
    torch.set_num_threads(n)
    try:
        yield
    finally:
        torch.set_num_threads(before)


def _progress_bar(total: int, desc: str, on: bool):
    if not on:
        return None
    import sys

    from tqdm import tqdm

    return tqdm(total=total, desc=desc, unit="step", file=sys.stderr, leave=False)


def train(policy: ChunkPolicy, params: list[torch.nn.Parameter], data: Samples, norm: Normaliser,
          spec: TrainSpec, desc: str = "train", progress: bool = False) -> dict:
    """Train ``params`` (a subset of ``policy``'s) in place with ``spec.threads`` torch threads;
    returns a JSON-able summary. ``progress``: draw a step bar named ``desc`` on stderr (the task's
    TaskContext says whether; it changes no result)."""
    with torch_threads(spec.threads):
        return _train(policy, params, data, norm, spec, desc, progress)


def _train(policy: ChunkPolicy, params: list[torch.nn.Parameter], data: Samples, norm: Normaliser,
           spec: TrainSpec, desc: str, progress: bool) -> dict:
    dev = device()
    torch.manual_seed(spec.seed)
    gen = torch.Generator().manual_seed(spec.seed)
    policy.to(dev).train()
    target = torch.from_numpy(norm.action(data.target)).to(dev)  # (N, K, A)
    mask = torch.from_numpy(data.mask).to(dev).float()  # (N, K)
    weight = torch.from_numpy(data.weight).to(dev)  # (N,)
    obs, feats, frames, proprio = None, None, None, None
    if data.obs is not None:  # the tokens stage's cache: the frozen base's observation tokens
        if not spec.cache_obs or any(p.requires_grad for p in policy.encoders.parameters()):
            raise ValueError("samples carry cached observation tokens, but the encoder trains. "
                             "Fix: build the samples from episodes (frames) for encoder LoRA or from-scratch training")
        obs = torch.from_numpy(data.obs).to(dev)  # (N, T_obs, D)
    else:
        proprio = torch.from_numpy(norm.proprio(data.proprio)).to(dev)  # (N, J)
        frames = torch.from_numpy(data.frames)  # (N, V, S, S, 3) uint8, moved per batch
    if spec.cache_obs and obs is None:
        frozen = [n for n, p in policy.named_parameters() if p.requires_grad and n.startswith("encoders.")
                  and ".kp." not in n and ".kp_proj." not in n]
        if frozen:
            raise ValueError(f"cache_obs needs the encoder trunk frozen, but {frozen[:3]} train. Fix: cache_obs=False")
        with torch.no_grad():
            parts = [policy.features(frames[i:i + 512].to(dev), proprio[i:i + 512]) for i in range(0, len(data), 512)]
            feats = [torch.cat([p[j] for p in parts]) for j in range(len(parts[0]))]
            if not any(p.requires_grad for p in policy.encoders.parameters()):
                obs, feats = policy.obs_from_features(feats), None  # (N, T_obs, D): act() alone trains
            else:  # encoder LoRA: keep the conv maps (half precision), re-run only the keypoint path
                feats = [f.half() if f.dim() == 4 else f for f in feats]
    opt = AdamW(params, lr=spec.lr, weight_decay=spec.weight_decay)  # torch's arithmetic, without torch._dynamo
    n, bsz = len(data), min(spec.batch, len(data))
    order = torch.randperm(n, generator=gen)
    pos, losses, t0, step, ended_by = 0, [], time.perf_counter(), 0, "steps"
    bar = _progress_bar(spec.steps, desc, progress)
    for step in range(spec.steps):
        elapsed = time.perf_counter() - t0
        if spec.max_seconds and elapsed > spec.max_seconds:
            ended_by = "max_seconds"  # a guard, not a budget: the result now depends on the clock
            break
        for g in opt.param_groups:
            g["lr"] = spec.lr * lr_factor(step / spec.steps, spec.warmup_frac)
        if pos + bsz > n:
            order, pos = torch.randperm(n, generator=gen), 0
        idx_cpu = order[pos:pos + bsz]
        idx = idx_cpu.to(dev)
        pos += bsz
        if obs is not None:
            pred = policy.act(obs[idx])  # (B, K, A)
        elif feats is not None:
            pred = policy.act(policy.obs_from_features([f[idx] for f in feats]))
        else:
            fr = frames[idx_cpu]
            ck = fr.to(dev) if spec.augment_px and spec.exact_colour_keypoints else None
            if spec.augment_px:
                fr = random_shift(fr, spec.augment_px, gen)
            pred = policy(fr.to(dev), proprio[idx], ck)
        err = (pred - target[idx]).abs().mean(-1)  # (B, K)
        per_sample = (err * mask[idx]).sum(1) / mask[idx].sum(1).clamp(min=1)  # (B,)
        loss = (weight[idx] * per_sample).mean()
        opt.zero_grad(set_to_none=True)
        loss.backward()
        torch.nn.utils.clip_grad_norm_(params, spec.grad_clip)
        opt.step()
        losses.append(float(loss.detach()))
        if bar:
            bar.update(1)
    else:
        step = spec.steps
    if bar:
        bar.close()
    policy.eval()
    tail = losses[-max(1, len(losses) // 10):] if losses else [float("nan")]
    return {"steps": step, "steps_planned": spec.steps, "seconds": round(time.perf_counter() - t0, 3),
            "ended_by": ended_by, "capped": ended_by != "steps", "threads": torch.get_num_threads(), "seed": spec.seed,
            "samples": n, "loss_first": losses[0] if losses else None, "loss_last": float(np.mean(tail)),
            "loss_curve": [round(x, 5) for x in losses[:: max(1, len(losses) // 100)]], "device": str(dev)}
