"""Fold LoRA adapters into the base weights: one plain ``ChunkPolicy`` for deployment.

A LoRALinear computes ``base(x) + s * x A^T B^T`` with s = alpha / rank, so its merged weight is
``W + s * B A`` (out, in). A LoRAConv adds ``s * conv1x1_B(conv_A(x))``; A uses the base's stride
and padding and B is 1x1, so the merged kernel is ``K + s * einsum(B, A)`` (out, in, k, k). The
merged policy has the base's module tree and state-dict names, and no adapter code at run time.
"""
from __future__ import annotations

import copy

import torch
from torch import nn

from pipeline.policy.lora import LoRAConv, LoRALinear


@torch.no_grad()
def merged_module(m: LoRALinear | LoRAConv) -> nn.Module:
    """One adapter-wrapped layer -> a plain copy of its base layer with the update folded in."""
    base = copy.deepcopy(m.base)
    if isinstance(m, LoRALinear):
        base.weight += m.scale * (m.lora_b @ m.lora_a)  # (out, r) @ (r, in) -> (out, in)
    else:
        base.weight += m.scale * torch.einsum("or,rikl->oikl", m.lora_b, m.lora_a)  # (out, in, k, k)
    base.weight.requires_grad_(False)
    return base


@torch.no_grad()
def merge_lora(policy: nn.Module) -> nn.Module:
    """A deep copy of ``policy`` with every LoRA layer folded into its base; ``policy`` is untouched.

    A policy without adapters comes back as an equal copy. The copy is in eval mode, gradients off.
    """
    out = copy.deepcopy(policy)
    wrapped = [(name, mod) for name, mod in out.named_modules() if isinstance(mod, (LoRALinear, LoRAConv))]
    for name, mod in wrapped:
        parent_name, _, attr = name.rpartition(".")
        parent = out.get_submodule(parent_name) if parent_name else out
        setattr(parent, attr, merged_module(mod))
    for p in out.parameters():
        p.requires_grad_(False)
    return out.eval()
