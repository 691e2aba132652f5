"""ChunkPolicy: an ACT-like action-chunking transformer sized for CPU training.

    frames (B, V, S, S, 3) uint8 --per-view conv encoder--> (B, V*(N+1[+1]), D) view tokens
    proprio (B, J) normalised    --linear------------------> (B, 1, D)   proprio token
    [view tokens | proprio | K learned action queries] + positions -> n_layers encoder blocks
    query outputs (B, K, D) --linear--> normalised action chunk (B, K, A)

Per view: N appearance tokens (the last conv map, projected), one learned spatial-softmax
keypoint token, and -- with ``colour_keypoints`` -- one token of weight-free colour-blob
centroids, which locates distinctly coloured objects to a fraction of a pixel (a stand-in for a
pretrained backbone, which cannot be downloaded here). The proprio vector is the config's
``proprio_keys`` concatenated: joint positions and, by default from pretraining, joint
velocities, which tell an arm descending onto a button from one retreating at the same pose.

No VAE (as in the HAND authors' policy). Transformer-only LoRA leaves the observation tokens
fixed, so fine-tuning computes them once (``obs_tokens``) and trains ``act`` alone; encoder LoRA
adapts the keypoint path, so fine-tuning caches ``features`` and re-runs only that path.
"""
from __future__ import annotations

import math

import torch
import torch.nn.functional as F
from torch import nn

from pipeline.policy.config import PolicyConfig
from pipeline.policy.control import resize_frames  # noqa: F401 - the policy's preprocessing, torch-free

KP_BETA0 = 2.0  # initial inverse temperature of the z-scored keypoint heat maps
# Colour keypoints (PolicyConfig.colour_keypoints): hard hue bins x 2 brightness levels + white
CK_HUE_BINS = 12  # 30 degrees each
CK_MIN_SAT, CK_MIN_VALUE, CK_VALUE_SPLIT = 0.35, 0.25, 0.65
CK_WHITE_MAX_SAT, CK_WHITE_MIN_VALUE = 0.18, 0.78
CK_BINS = 2 * CK_HUE_BINS + 1
CK_FEATURES = 4  # per bin: centroid x, centroid y in [-1, 1], present flag, log mass


def colour_bins(rgb: torch.Tensor) -> torch.Tensor:
    """(..., 3) float RGB in [0, 1] -> (...) long colour bin: hue x brightness, white, or -1 (no object colour)."""
    r, g, bl = rgb.unbind(-1)
    mx, mn = rgb.max(-1).values, rgb.min(-1).values
    d = mx - mn + 1e-6
    hue = torch.where(mx == r, ((g - bl) / d) % 6, torch.where(mx == g, (bl - r) / d + 2, (r - g) / d + 4)) / 6
    sat = (mx - mn) / (mx + 1e-6)
    hb = (hue * CK_HUE_BINS).long().clamp(0, CK_HUE_BINS - 1)
    idx = torch.where((sat >= CK_MIN_SAT) & (mx >= CK_MIN_VALUE), 2 * hb + (mx >= CK_VALUE_SPLIT).long(),
                      torch.full_like(hb, -1))
    return torch.where((sat < CK_WHITE_MAX_SAT) & (mx >= CK_WHITE_MIN_VALUE), torch.full_like(hb, CK_BINS - 1), idx)


_CK_LUT: dict[str, torch.Tensor] = {}  # device -> (32768,) bin of every 5-bit-per-channel colour


def _colour_lut(device: torch.device) -> torch.Tensor:
    if str(device) not in _CK_LUT:
        q = torch.arange(32, dtype=torch.float32)
        rgb = torch.stack(torch.meshgrid(q, q, q, indexing="ij"), -1).view(-1, 3)  # (32768, 3), r major
        _CK_LUT[str(device)] = colour_bins((rgb * 8 + 4) / 255.0).to(device)  # bin centres
    return _CK_LUT[str(device)]


def colour_keypoints(img_u8: torch.Tensor) -> torch.Tensor:
    """(B, S, S, 3) uint8 RGB -> (B, CK_BINS * CK_FEATURES) weight-free colour-blob features.

    Each saturated pixel falls in one hue x brightness bin (or the white bin; ``colour_bins``,
    looked up at 5 bits per channel); per bin the centroid of its pixels, whether any are present,
    and how many (log). A distinctly coloured object -- a green block, an orange gripper marker --
    is located to a fraction of a pixel, which the small learned conv path alone does not manage
    from a few thousand play frames.
    """
    b, s = img_u8.shape[0], img_u8.shape[1]
    c = (img_u8.flatten(1, 2) >> 3).long()  # (B, S*S, 3) 5-bit channels
    idx = _colour_lut(img_u8.device)[(c[..., 0] << 10) | (c[..., 1] << 5) | c[..., 2]]  # (B, S*S)
    grid = (torch.arange(s, dtype=torch.float32, device=img_u8.device) + 0.5) / s * 2 - 1
    gx, gy = grid.repeat(s).expand(b, -1), grid.repeat_interleave(s).expand(b, -1)  # (B, S*S) pixel centres
    keep = idx >= 0
    slot = (torch.arange(b, device=img_u8.device)[:, None] * CK_BINS + idx)[keep]  # (M,) image x bin of each pixel
    tally = lambda w: torch.bincount(slot, w, minlength=b * CK_BINS).view(b, CK_BINS)  # noqa: E731
    mass = tally(None).float()  # (B, NB) pixels per bin
    cx = tally(gx[keep]) / mass.clamp(min=1)
    cy = tally(gy[keep]) / mass.clamp(min=1)
    feats = torch.stack([cx, cy, (mass > 0).float(), torch.log1p(mass) / math.log(s * s)], -1)  # (B, NB, 4)
    return feats.view(b, -1)


class ViewEncoder(nn.Module):
    """(B, S, S, 3) uint8 -> (B, N + 1, D) tokens.

    Stride-2 convs. On the first conv's map (S/2, where colours and edges already separate) a
    spatial softmax turns each of P heat maps into an expected (x, y) position -- precise
    object and gripper keypoints -- projected to one token; the last map (S/8) is flattened
    and projected to N appearance tokens (door angle, pot, lid: what is where, coarsely).
    """

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        convs, c_in = [], 3
        for i, c in enumerate(cfg.conv_channels):
            k = 5 if i == 0 else 3
            convs.append(nn.Sequential(nn.Conv2d(c_in, c, k, stride=2, padding=k // 2), nn.GELU()))
            c_in = c
        self.first, self.rest = convs[0], nn.Sequential(*convs[1:])
        self.kp = nn.Conv2d(cfg.conv_channels[0], cfg.keypoints, 3, padding=1)  # one heat map per keypoint
        flat = cfg.conv_channels[-1] * cfg.feature_side ** 2  # C * (S/8)^2
        self.proj = nn.Linear(flat, cfg.tokens_per_view * cfg.d_model)
        self.kp_proj = nn.Linear(2 * cfg.keypoints, cfg.d_model)
        self.ck_proj = nn.Linear(CK_BINS * CK_FEATURES, cfg.d_model) if cfg.colour_keypoints else None
        self.kp_beta = (nn.Parameter(torch.full((cfg.keypoints,), math.log(KP_BETA0)))  # (P,) log inverse temperature
                        if cfg.kp_norm else None)
        side = cfg.image_size // 2
        grid = (torch.arange(side, dtype=torch.float32) + 0.5) / side * 2 - 1  # cell centres in [-1, 1]
        self.register_buffer("grid", grid, persistent=False)
        self.n, self.d = cfg.tokens_per_view, cfg.d_model

    def trunk(self, img_u8: torch.Tensor, ck_u8: torch.Tensor | None = None) -> tuple[torch.Tensor, torch.Tensor]:
        """(B, S, S, 3) uint8 -> first conv map h (B, C0, S/2, S/2) and appearance tokens (B, N', D):
        N' = N, plus one colour-keypoint token with ``colour_keypoints``. ``ck_u8``: the views the
        colour keypoints are read from, if not ``img_u8`` (training: the unshifted views)."""
        x = img_u8.permute(0, 3, 1, 2).float() / 255.0 - 0.5  # (B, 3, S, S) in [-0.5, 0.5]
        h = self.first(x)  # (B, C0, S/2, S/2)
        app = self.proj(self.rest(h).flatten(1)).view(-1, self.n, self.d)  # (B, N, D)
        if self.ck_proj is not None:
            ck = colour_keypoints(img_u8 if ck_u8 is None else ck_u8)
            app = torch.cat([app, self.ck_proj(ck)[:, None]], 1)  # (B, N + 1, D)
        return h, app

    def keypoint_token(self, h: torch.Tensor) -> torch.Tensor:
        """first conv map (B, C0, S/2, S/2) -> (B, 1, D) spatial-softmax keypoint token."""
        b, _, hh, ww = h.shape
        logit = self.kp(h).flatten(2)  # (B, P, S/2 * S/2)
        if self.kp_beta is not None:
            # z-score each map, then a learned inverse temperature: raw conv logits are tiny (std ~0.03
            # in a trained base), so a plain softmax stays ~uniform and keypoints sit near the centre
            logit = (logit - logit.mean(-1, keepdim=True)) / (logit.std(-1, keepdim=True) + 1e-5)
            logit = logit * self.kp_beta.exp()[:, None]
        heat = logit.softmax(-1).view(b, -1, hh, ww)  # (B, P, S/2, S/2), sums to 1
        kx = (heat.sum(2) * self.grid).sum(-1)  # (B, P) expected x in [-1, 1]
        ky = (heat.sum(3) * self.grid).sum(-1)  # (B, P) expected y
        return self.kp_proj(torch.cat([kx, ky], -1))[:, None]  # (B, 1, D)

    def forward(self, img_u8: torch.Tensor) -> torch.Tensor:
        h, app = self.trunk(img_u8)
        return torch.cat([app, self.keypoint_token(h)], 1)  # (B, N' + 1, D)


class Block(nn.Module):
    """Pre-LN transformer block; q/k/v/o and ff1/ff2 are plain nn.Linear so LoRA can wrap them."""

    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        d = cfg.d_model
        self.h = cfg.n_heads
        self.ln1, self.ln2 = nn.LayerNorm(d), nn.LayerNorm(d)
        self.q, self.k, self.v, self.o = (nn.Linear(d, d) for _ in range(4))
        self.ff1, self.ff2 = nn.Linear(d, cfg.ff_dim), nn.Linear(cfg.ff_dim, d)
        self.drop = nn.Dropout(cfg.dropout)

    def forward(self, x: torch.Tensor, last: int = 0) -> torch.Tensor:
        """(B, T, D) -> (B, T, D); with ``last`` > 0 only the last ``last`` rows, (B, last, D). Those
        still attend to all T tokens, but no query, output or feed-forward work goes to rows that
        nobody reads (in the final block, every observation row: ~20% of a fine-tune step)."""
        b, t, d = x.shape
        y = self.ln1(x)
        k, v = (m(y).view(b, t, self.h, d // self.h).transpose(1, 2) for m in (self.k, self.v))  # (B, H, T, D/H)
        if last:
            x, y = x[:, -last:], y[:, -last:]
        q = self.q(y).view(b, -1, self.h, d // self.h).transpose(1, 2)  # (B, H, T', D/H)
        a = F.scaled_dot_product_attention(q, k, v).transpose(1, 2).reshape(b, -1, d)  # (B, T', D)
        x = x + self.drop(self.o(a))
        return x + self.drop(self.ff2(F.gelu(self.ff1(self.ln2(x)))))


class ChunkPolicy(nn.Module):
    def __init__(self, cfg: PolicyConfig):
        super().__init__()
        self.cfg = cfg
        self.encoders = nn.ModuleDict({cam: ViewEncoder(cfg) for cam in cfg.cameras})
        self.proprio = nn.Linear(cfg.proprio_dim, cfg.d_model)
        self.queries = nn.Parameter(torch.randn(cfg.chunk, cfg.d_model) * 0.02)  # (K, D)
        self.pos = nn.Parameter(torch.randn(cfg.n_tokens, cfg.d_model) * 0.02)  # (T, D)
        self.blocks = nn.ModuleList(Block(cfg) for _ in range(cfg.n_layers))
        self.ln = nn.LayerNorm(cfg.d_model)
        self.head = nn.Linear(cfg.d_model, cfg.action_dim)

    def features(self, frames_u8: torch.Tensor, proprio: torch.Tensor,
                 ck_u8: torch.Tensor | None = None) -> list[torch.Tensor]:
        """The parts of the observation that fine-tuning may cache: per view its first conv map h
        (B, C0, S/2, S/2) and appearance tokens (B, N, D), then the proprio token (B, 1, D).
        Encoder LoRA (``add_lora(encoder=True)``) only touches the keypoint path after h.
        ``ck_u8`` (B, V, S, S, 3): views for the colour keypoints, if not ``frames_u8``."""
        out = []
        for i, enc in enumerate(self.encoders.values()):
            out.extend(enc.trunk(frames_u8[:, i], None if ck_u8 is None else ck_u8[:, i]))
        return out + [self.proprio(proprio)[:, None]]

    def obs_from_features(self, feats: list[torch.Tensor]) -> torch.Tensor:
        """``features`` output -> observation tokens (B, V*(N+1) + 1, D)."""
        views = [torch.cat([feats[2 * i + 1], enc.keypoint_token(feats[2 * i].float())], 1)
                 for i, enc in enumerate(self.encoders.values())]  # V x (B, N + 1, D)
        return torch.cat(views + [feats[-1]], dim=1)

    def obs_tokens(self, frames_u8: torch.Tensor, proprio: torch.Tensor,
                   ck_u8: torch.Tensor | None = None) -> torch.Tensor:
        """frames (B, V, S, S, 3) uint8, proprio (B, J) normalised -> (B, V*(N+1) + 1, D)."""
        return self.obs_from_features(self.features(frames_u8, proprio, ck_u8))

    def act(self, obs: torch.Tensor) -> torch.Tensor:
        """obs tokens (B, V*(N+1) + 1, D) -> normalised action chunk (B, K, A)."""
        q = self.queries.expand(obs.shape[0], -1, -1)  # (B, K, D)
        x = torch.cat([obs, q], dim=1) + self.pos  # (B, T, D)
        for i, blk in enumerate(self.blocks):
            x = blk(x, last=self.cfg.chunk if i == len(self.blocks) - 1 else 0)  # the final block: queries only
        return self.head(self.ln(x))  # (B, K, A)

    def forward(self, frames_u8: torch.Tensor, proprio: torch.Tensor, ck_u8: torch.Tensor | None = None) -> torch.Tensor:
        return self.act(self.obs_tokens(frames_u8, proprio, ck_u8))


def n_params(module: nn.Module, trainable_only: bool = False) -> int:
    return sum(p.numel() for p in module.parameters() if p.requires_grad or not trainable_only)
