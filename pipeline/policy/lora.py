"""LoRA adapters on the transformer's attention (q, k, v, o) and feed-forward (ff1, ff2) linears,
optionally also on each view encoder's keypoint conv and projection (``encoder=True``).

``add_lora`` replaces each targeted ``nn.Linear`` by ``LoRALinear(base)``; the base linear keeps
its weight tensors and is frozen (``requires_grad=False``) -- unlike the public HAND code, where a
*computed* weight was marked frozen and the real base weights kept training. ``freeze_base``
freezes every non-adapter parameter of the whole policy, and ``adapter_parameters`` is the only
list handed to the optimiser. A zero-initialised ``B`` makes an untrained adapter a no-op; ``A``
is drawn from a generator seeded by ``add_lora(seed=...)``, never from the global torch RNG, so an
adapter does not depend on what the process ran before.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

TARGETS = ("q", "k", "v", "o", "ff1", "ff2")  # Linear names inside each Block
ENCODER_TARGETS = ("kp", "kp_proj")  # keypoint heat-map conv and its projection, in each ViewEncoder
ADAPTER_TAG = ".lora_"  # substring of every adapter parameter name


class LoRALinear(nn.Module):
    """y = base(x) + (alpha / rank) * x A^T B^T, with A (r, in), B (out, r)."""

    def __init__(self, base: nn.Linear, rank: int, alpha: float, gen: torch.Generator | None = None):
        super().__init__()
        self.base = base
        self.scale = alpha / rank
        self.lora_a = nn.Parameter(torch.empty(rank, base.in_features))
        self.lora_b = nn.Parameter(torch.zeros(base.out_features, rank))
        nn.init.kaiming_uniform_(self.lora_a, a=math.sqrt(5), generator=gen)
        for p in self.base.parameters():
            p.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        return self.base(x) + (x @ self.lora_a.t() @ self.lora_b.t()) * self.scale


class LoRAConv(nn.Module):
    """y = base(x) + (alpha / rank) * conv1x1_B(conv_A(x)): A (r, in, k, k) with the base's stride and
    padding, B (out, r) -- a rank-r update of the kernel, computed at r channels."""

    def __init__(self, base: nn.Conv2d, rank: int, alpha: float, gen: torch.Generator | None = None):
        super().__init__()
        self.base = base
        self.scale = alpha / rank
        self.lora_a = nn.Parameter(torch.empty(rank, base.in_channels, *base.kernel_size))
        self.lora_b = nn.Parameter(torch.zeros(base.out_channels, rank))
        nn.init.kaiming_uniform_(self.lora_a, a=math.sqrt(5), generator=gen)
        for p in self.base.parameters():
            p.requires_grad_(False)

    def forward(self, x: torch.Tensor) -> torch.Tensor:
        z = F.conv2d(x, self.lora_a, None, self.base.stride, self.base.padding)  # (B, r, H', W')
        return self.base(x) + torch.einsum("or,brhw->bohw", self.lora_b, z) * self.scale


def _wrap(owner: nn.Module, name: str, rank: int, alpha: float, gen: torch.Generator) -> None:
    mod = getattr(owner, name)
    if isinstance(mod, (LoRALinear, LoRAConv)):
        raise ValueError(f"module already has a LoRA adapter on {name}; build a fresh policy first")
    cls = LoRAConv if isinstance(mod, nn.Conv2d) else LoRALinear
    setattr(owner, name, cls(mod, rank, alpha, gen))


def add_lora(policy: nn.Module, rank: int = 8, alpha: float = 8.0, encoder: bool = False, seed: int = 0) -> nn.Module:
    """Wrap the target linears of every block in place (and, with ``encoder``, each view encoder's
    keypoint conv and projection, so adaptation can re-aim the keypoints at task objects);
    returns ``policy``. Errors if adapters are already present. ``seed`` fixes every ``A`` draw
    (in a fixed module order), independent of the global torch RNG."""
    gen = torch.Generator().manual_seed(seed)
    for blk in policy.blocks:
        for name in TARGETS:
            _wrap(blk, name, rank, alpha, gen)
    if encoder:
        for enc in policy.encoders.values():
            for name in ENCODER_TARGETS:
                _wrap(enc, name, rank, alpha, gen)
    freeze_base(policy)
    return policy


def has_encoder_lora(policy: nn.Module) -> bool:
    return any(ADAPTER_TAG in n for n, _ in policy.encoders.named_parameters())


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
