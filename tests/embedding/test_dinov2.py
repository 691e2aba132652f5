"""The dinov2 embedder against transformers' own preprocessing + model, on a tiny random Dinov2
saved here with save_pretrained (no download)."""
from __future__ import annotations

import numpy as np
import pytest
import torch
import transformers

from pipeline.embedding import EmbedderError
from pipeline.stages import embed
from schemas.artefact import Artefact


@pytest.fixture(scope="module")
def tiny_dinov2(tmp_path_factory):
    d = tmp_path_factory.mktemp("dinov2")
    cfg = transformers.Dinov2Config(hidden_size=32, num_hidden_layers=2, num_attention_heads=2,
                                    intermediate_size=64, patch_size=14, image_size=28)
    torch.manual_seed(0)
    transformers.Dinov2Model(cfg).eval().save_pretrained(d)
    return d


def _episode(frames):
    return Artefact("episode", 1, {"frames/external": frames, "t_ns": np.arange(len(frames), dtype=np.int64)},
                    {"kind": "hand", "cameras": ["external"], "log_id": "x" * 64})


@pytest.mark.parametrize("pooling", ["cls", "mean"])
def test_dinov2_matches_transformers(tiny_dinov2, pooling):
    from transformers import BitImageProcessor, Dinov2Model
    from transformers.utils.constants import IMAGENET_DEFAULT_MEAN, IMAGENET_DEFAULT_STD

    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (3, 28, 28, 3), dtype=np.uint8)  # already at the input size: no resize
    p = embed.EmbedParams(backend="dinov2", dinov2_dir=str(tiny_dinov2), pooling=pooling, image_size=28, batch_size=2)
    art = embed.run(p, {"episode": _episode(frames)})
    assert art.meta["pooling"] == pooling and art.meta["dim"] == 32 and art.arrays["emb"].shape == (3, 32)

    proc = BitImageProcessor(do_resize=False, do_center_crop=False, do_convert_rgb=False, do_rescale=True,
                             rescale_factor=1 / 255, do_normalize=True, image_mean=IMAGENET_DEFAULT_MEAN,
                             image_std=IMAGENET_DEFAULT_STD)
    pix = proc(images=list(frames), return_tensors="pt")["pixel_values"]
    with torch.no_grad():
        out = Dinov2Model.from_pretrained(tiny_dinov2).eval()(pixel_values=pix)
    ref = out.pooler_output if pooling == "cls" else out.last_hidden_state[:, 1:].mean(dim=1)
    np.testing.assert_allclose(art.arrays["emb"], ref.numpy(), rtol=1e-4, atol=1e-5)


def test_dinov2_resizes_any_frame(tiny_dinov2):
    frames = np.zeros((2, 40, 50, 3), np.uint8)
    p = embed.EmbedParams(backend="dinov2", dinov2_dir=str(tiny_dinov2), image_size=28)
    assert embed.run(p, {"episode": _episode(frames)}).arrays["emb"].shape == (2, 32)


def test_dinov2_bad_inputs(tmp_path, tiny_dinov2):
    frames = np.zeros((1, 28, 28, 3), np.uint8)
    with pytest.raises(EmbedderError, match="dinov2_dir"):
        embed.run(embed.EmbedParams(backend="dinov2", dinov2_dir=str(tmp_path)), {"episode": _episode(frames)})
    with pytest.raises(EmbedderError, match="multiple of the patch size"):
        embed.run(embed.EmbedParams(backend="dinov2", dinov2_dir=str(tiny_dinov2), image_size=30),
                  {"episode": _episode(frames)})
