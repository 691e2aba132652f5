"""LoRA adapters on the transformer's attention (q, k, v, o) and feed-forward (ff1, ff2) linears.

``add_lora`` replaces each targeted ``nn.Linear`` by ``LoRALinear(base)``; the base linear keeps
its weight tensors and is frozen (``requires_grad=False``) -- unlike the public HAND code, where a
*computed* weight was marked frozen and the real base weights kept training. ``freeze_base``
freezes every non-adapter parameter of the whole policy, and ``adapter_parameters`` is the only
list handed to the optimiser. A zero-initialised ``B`` makes an untrained adapter a no-op.
"""
from __future__ import annotations

import math

import torch
from torch import nn

TARGETS = ("q", "k", "v", "o", "ff1", "ff2")  # Linear names inside each Block
ADAPTER_TAG = ".lora_"  # substring of every adapter parameter name


class LoRALinear(nn.Module):
    """y = base(x) + (alpha / rank) * x A^T B^T, with A (r, in), B (out, r)."""

    def __init__(self, base: nn.Linear, rank: int, alpha: float):
        super().__init__()
        self.base = base
        self.scale = alpha / rank
        self.lora_a = nn.Parameter(torch.empty(rank, base.in_features))
        self.lora_b = nn.Parameter(torch.zeros(base.out_features, rank))
        nn.init.kaiming_uniform_(self.lora_a, a=math.sqrt(5))
        for p in self.base.parameters():
            p.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.base(x) + (x @ self.lora_a.t() @ self.lora_b.t()) * self.scale


def add_lora(policy: nn.Module, rank: int = 8, alpha: float = 8.0) -> nn.Module:
    """Wrap the target linears of every block in place; returns ``policy`` (idempotent-safe: errors if present)."""
    for blk in policy.blocks:
        for name in TARGETS:
            lin = getattr(blk, name)
            if isinstance(lin, LoRALinear):
                raise ValueError(f"block already has a LoRA adapter on {name}; build a fresh policy first")
            setattr(blk, name, LoRALinear(lin, rank, alpha))
    freeze_base(policy)
    return policy


def freeze_base(policy: nn.Module) -> None:
    for name, p in policy.named_parameters():
        p.requires_grad_(ADAPTER_TAG in name)


def adapter_parameters(policy: nn.Module) -> list[nn.Parameter]:
    return [p for n, p in policy.named_parameters() if ADAPTER_TAG in n]


def adapter_state(policy: nn.Module) -> dict[str, torch.Tensor]:
    return {n: p.detach().clone() for n, p in policy.named_parameters() if ADAPTER_TAG in n}


def base_state(policy: nn.Module) -> dict[str, torch.Tensor]:
    """State dict of the base policy under its *original* names (``blocks.0.q.base.weight`` -> ``blocks.0.q.weight``)."""
    return {n.replace(".base.", "."): t.detach().clone() for n, t in policy.state_dict().items() if ADAPTER_TAG not in n}


def trainable_share(policy: nn.Module) -> float:
    """Trainable parameters / all parameters (adapters included)."""
    total = sum(p.numel() for p in policy.parameters())
    return sum(p.numel() for p in policy.parameters() if p.requires_grad) / total
