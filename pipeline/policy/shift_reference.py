"""The random shift's former implementation, kept as its reference.

``pipeline.policy.train.random_shift`` must give these bits (``tests/policy/test_train.py``), and
``bench/bench_random_shift.py`` times it as the baseline. Training does not call it.
"""
from __future__ import annotations

import torch
import torch.nn.functional as F


def padded_float_crop(x: torch.Tensor, pad: int, gen: torch.Generator) -> torch.Tensor:
    """The former implementation: replicate-pad a float copy, crop at the random offset, round back."""
    b, v, s = x.shape[:3]
    flat = x.reshape(b * v, s, s, 3).permute(0, 3, 1, 2).float()
    padded = F.pad(flat, (pad, pad, pad, pad), mode="replicate")
    off = torch.randint(0, 2 * pad + 1, (b * v, 2), generator=gen)
    rows = off[:, 0, None] + torch.arange(s)
    cols = off[:, 1, None] + torch.arange(s)
    out = padded[torch.arange(b * v)[:, None, None, None], torch.arange(3)[None, :, None, None],
                 rows[:, None, :, None], cols[:, None, None, :]]
    return out.round().clamp(0, 255).to(torch.uint8).permute(0, 2, 3, 1).reshape(x.shape)
