"""Typed policy config. Shapes use B = batch, V = views (cameras), N = tokens per view, K = chunk.

Defaults are sized for a 2-core CPU (see docs: "Measured on this kind of machine"): 64 px views,
4 tokens per view, d_model 128, 3 encoder-only layers with the action queries appended.
"""
from __future__ import annotations

from dataclasses import dataclass
from pipeline.config import check


@dataclass(frozen=True)
class PolicyConfig:
    cameras: tuple[str, ...] = ("external", "over_shoulder")  # V views, each its own conv encoder
    image_size: int = 64  # px; frames (128 px in the logs) are area-resized to (S, S) before the encoder
    proprio_dim: int = 7  # J: the concatenated proprio_keys arrays -> one proprio token
    # episode arrays (and env observation keys) that make the proprio vector, concatenated in order;
    # joint velocities tell a descending arm from a retreating one at the same pose
    proprio_keys: tuple[str, ...] = ("joint_pos_rad",)
    action_dim: int = 7  # A: action in force at each frame
    chunk: int = 5  # K actions per query = 1 s at 5 Hz
    d_model: int = 128  # D
    n_heads: int = 4
    n_layers: int = 3  # encoder-only over [view tokens | proprio | K action queries]
    ff_dim: int = 512  # feed-forward width
    conv_channels: tuple[int, ...] = (16, 32, 64)  # stride-2 convs: (S, S) -> (S/8, S/8) by default
    tokens_per_view: int = 4  # N: a learned spatial projection of the flattened conv map -> N x D
    keypoints: int = 32  # P: spatial-softmax keypoints at S/2 -> (x, y) each -> one more token per view
    kp_norm: bool = False  # z-score each heat map, times a learned inverse temperature, before the softmax
    colour_keypoints: bool = False  # one more token per view: weight-free colour-blob centroids (model.colour_keypoints)
    dropout: float = 0.0

    def __post_init__(self):
        check(len(self.cameras) >= 1, f"cameras must name at least one camera, got {self.cameras}")
        down = 2 ** len(self.conv_channels)
        check(self.image_size % down == 0 and self.image_size >= down,
              f"image_size must be a multiple of {down} (2^len(conv_channels)), got {self.image_size}")
        check(self.proprio_dim >= 1, f"proprio_dim must be >= 1, got {self.proprio_dim}")
        check(len(self.proprio_keys) >= 1 and len(set(self.proprio_keys)) == len(self.proprio_keys),
              f"proprio_keys must name one or more distinct arrays, got {self.proprio_keys}")
        check(self.action_dim >= 1, f"action_dim must be >= 1, got {self.action_dim}")
        check(self.chunk >= 1, f"chunk must be >= 1, got {self.chunk}")
        check(self.d_model % self.n_heads == 0,
              f"d_model must be divisible by n_heads, got {self.d_model} and {self.n_heads}")
        check(self.n_layers >= 1, f"n_layers must be >= 1, got {self.n_layers}")
        check(self.tokens_per_view >= 1, f"tokens_per_view must be >= 1, got {self.tokens_per_view}")
        check(len(self.conv_channels) >= 2, f"conv_channels needs >= 2 layers, got {self.conv_channels}")
        check(self.keypoints >= 1, f"keypoints must be >= 1, got {self.keypoints}")
        check(0.0 <= self.dropout < 1.0, f"dropout must be in [0, 1), got {self.dropout}")

    @property
    def feature_side(self) -> int:
        return self.image_size // 2 ** len(self.conv_channels)  # conv map side, px

    @property
    def n_obs_tokens(self) -> int:
        per_view = self.tokens_per_view + 1 + int(self.colour_keypoints)  # appearance + keypoint (+ colour) tokens
        return len(self.cameras) * per_view + 1  # + the proprio token

    @property
    def n_tokens(self) -> int:
        return self.n_obs_tokens + self.chunk


def config_from_dict(d: dict) -> PolicyConfig:
    from pipeline.config import build

    return build(PolicyConfig, d, "policy.config")


@dataclass(frozen=True)
class TrainingParams:
    """The training block the pretrain and finetune params share (each redeclares the budget fields
    with its own defaults). The TOML keys stay flat: ``[stages.pretrain] steps = 3000``.

    ``train_spec`` is how a stage turns it into the loop's ``TrainSpec`` (pipeline/policy/train.py).
    """
    steps: int  # optimiser steps: the budget (the schedule follows steps only)
    max_seconds: float  # guard only (0 = none): stops the run and flags it (summary ``capped``)
    lr: float
    batch: int = 64
    weight_decay: float = 1e-3
    warmup_frac: float = 0.1
    grad_clip: float = 1.0
    augment_px: int = 4  # random-shift augmentation, px (only where the encoder trains)
    seed: int = 0
    # torch CPU threads for the run; results are bit-identical only at the same count
    threads: int = 1

    def __post_init__(self):
        check(self.steps >= 1, f"steps must be >= 1, got {self.steps}")
        check(self.max_seconds >= 0, f"max_seconds must be >= 0 (0 = no cap), got {self.max_seconds}")
        check(self.batch >= 1, f"batch must be >= 1, got {self.batch}")
        check(self.lr > 0, f"lr must be > 0, got {self.lr}")
        check(0 <= self.warmup_frac < 1, f"warmup_frac must be in [0, 1), got {self.warmup_frac}")
        check(self.grad_clip > 0, f"grad_clip must be > 0, got {self.grad_clip}")
        check(self.augment_px >= 0, f"augment_px must be >= 0, got {self.augment_px}")
        check(self.threads >= 1,
              f"threads must be >= 1 (torch CPU threads, recorded for reproducibility), got {self.threads}")

    def train_spec(self, cache_obs: bool = False) -> TrainSpec:
        """The loop's spec. ``cache_obs``: the encoder is frozen and sees cached tokens, so no shift
        augmentation (``augment_px`` = 0)."""
        return TrainSpec(steps=self.steps, max_seconds=self.max_seconds, batch=self.batch, lr=self.lr,
                         weight_decay=self.weight_decay, warmup_frac=self.warmup_frac, grad_clip=self.grad_clip,
                         seed=self.seed, augment_px=0 if cache_obs else self.augment_px, cache_obs=cache_obs,
                         threads=self.threads)


@dataclass(frozen=True, kw_only=True)
class TrainSpec:
    """What one training run does (built by keyword; the stages build it from their TrainingParams)."""

    steps: int
    max_seconds: float  # 0 = no time cap
    batch: int
    lr: float
    weight_decay: float
    warmup_frac: float
    grad_clip: float
    seed: int
    augment_px: int = 0  # random-shift augmentation of the views, px (only when the encoder trains)
    cache_obs: bool = False  # encoder trunk frozen: cache its outputs once (train act(), plus keypoint LoRA)
    threads: int = 1  # torch CPU threads for the run (part of what makes it reproducible)
    # True: colour keypoints come from the unshifted views, so the shift augmentation blurs only the
    # learned conv features, not the objects' positions (measured on dev: experiments/exact_keypoints_dev.py)
    exact_colour_keypoints: bool = False
