"""Policy artefacts <-> modules. Tensors travel as safetensors arrays; nothing is unpickled.

kind "base":    the pretrained policy's full state dict (original names) + config + norm stats.
kind "adapter": only the LoRA tensors (``blocks.0.q.lora_a`` ...) + rank/alpha + the base's
                digest; one base serves many adapters.
kind "full":    a whole policy trained without pretraining (HAND without pretraining).
"""
from __future__ import annotations

import hashlib
from typing import Any

import numpy as np
import torch

from pipeline.config import to_dict
from pipeline.errors import StageError
from pipeline.policy.config import PolicyConfig, config_from_dict
from pipeline.policy.data import Normaliser
from pipeline.policy.lora import add_lora
from pipeline.policy.model import ChunkPolicy
from schemas.artefact import Artefact
from schemas.layouts import POLICY

KINDS = ("base", "adapter", "full")


def state_arrays(state: dict[str, torch.Tensor]) -> dict[str, np.ndarray]:
    return {k: v.detach().cpu().float().numpy().copy() for k, v in state.items()}


def digest(arrays: dict[str, np.ndarray]) -> str:
    """sha256 over names and bytes of a state dict: ties an adapter to the base it was trained on."""
    h = hashlib.sha256()
    for k in sorted(arrays):
        h.update(k.encode())
        h.update(np.ascontiguousarray(arrays[k]).tobytes())
    return h.hexdigest()


def policy_artefact(kind: str, arrays: dict[str, np.ndarray], cfg: PolicyConfig, norm: dict,
                    train: dict, **extra: Any) -> Artefact:
    assert kind in KINDS, kind
    return POLICY.artefact(arrays, {"config": to_dict(cfg), "norm": norm, "kind": kind, "train": train, **extra})


def _load(model: torch.nn.Module, arrays: dict[str, np.ndarray], where: str, strict_keys: set[str]) -> None:
    missing = sorted(strict_keys - set(arrays))
    unexpected = sorted(set(arrays) - strict_keys)
    if missing or unexpected:
        raise StageError(f"{where}: tensors do not match the policy config (missing {missing[:4]}, "
                         f"unexpected {unexpected[:4]}). Fix: retrain it with the current code")
    model.load_state_dict({k: torch.from_numpy(np.array(v)) for k, v in arrays.items()}, strict=False)


def load_policy(base: Artefact, adapter: Artefact | None = None) -> tuple[ChunkPolicy, Normaliser]:
    """Build the policy to run: base alone, base + LoRA adapter, or a full (scratch) policy."""
    base.require("policy")
    if base.meta.get("kind") != "base":
        raise StageError(f"expected a base policy, got kind {base.meta.get('kind')!r}. Fix: pass the pretrain output")
    if adapter is not None and adapter.require("policy").meta.get("kind") == "full":
        art = adapter
        model = ChunkPolicy(config_from_dict(art.meta["config"]))
        _load(model, art.arrays, "full policy", set(model.state_dict()))
        return model.eval(), Normaliser(art.meta["norm"])
    model = ChunkPolicy(config_from_dict(base.meta["config"]))
    _load(model, base.arrays, "base policy", set(model.state_dict()))
    if adapter is not None:
        if adapter.meta.get("kind") != "adapter":
            raise StageError(f"expected an adapter, got kind {adapter.meta.get('kind')!r}")
        if adapter.meta.get("base_digest") not in (None, digest(base.arrays)):
            raise StageError("adapter was trained on a different base policy. Fix: re-run finetune on this base")
        lora = adapter.meta["lora"]
        add_lora(model, lora["rank"], lora["alpha"], encoder=bool(lora.get("encoder", False)))
        keys = {k for k in model.state_dict() if ".lora_" in k}
        _load(model, adapter.arrays, "adapter", keys)
    return model.eval(), Normaliser(base.meta["norm"])
