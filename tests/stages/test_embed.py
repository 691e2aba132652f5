"""embed: the offline layout embedder moves with the scene's layout, not with pixel noise."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError
from pipeline.stages import embed
from schemas.artefact import Artefact


def _ep(frames):
    return Artefact("episode", 1, {"frames/external": frames, "t_ns": np.arange(len(frames), dtype=np.int64)},
                    {"kind": "play", "cameras": ["external"]})


def test_layout_embedding_tracks_object_moves():
    rng = np.random.default_rng(0)
    base = np.full((64, 64, 3), (110, 120, 130), np.uint8)
    a = base.copy()
    a[10:22, 10:22] = (200, 30, 30)  # a red block, left
    b = base.copy()
    b[10:22, 40:52] = (200, 30, 30)  # the same block moved right
    noisy = np.clip(a + rng.normal(0, 4, a.shape), 0, 255).astype(np.uint8)
    p = embed.EmbedParams(backend="layout", grid=16)
    art = embed.run(p, {"episode": _ep(np.stack([a, noisy, b]))})
    e = art.arrays["emb"]
    assert e.shape == (3, 3 * 16 * 16 + 2) and art.meta["backend"] == "layout" and art.meta["pooling"] == "grid+effector"
    assert ((e[0] - e[2]) ** 2).sum() > 20 * ((e[0] - e[1]) ** 2).sum()
    np.testing.assert_array_equal(embed.run(p, {"episode": _ep(np.stack([a]))}).arrays["emb"][0], e[0])


def test_layout_embedding_carries_the_effector_position():
    from pipeline.tracking.synthetic import episode

    ep, gt, _ = episode("play", T=12)
    e = embed.run(embed.EmbedParams(backend="layout", effector_weight=10.0), {"episode": ep}).arrays["emb"]
    np.testing.assert_allclose(e[:, -2:] / 10.0 * 128, gt, atol=1.0)  # the marker, in the embedding
    e0 = embed.run(embed.EmbedParams(backend="layout", effector_weight=0.0), {"episode": ep}).arrays["emb"]
    assert (e0[:, -2:] == 0).all() and np.allclose(e0[:, :-2], e[:, :-2])


@pytest.mark.parametrize("bad, match", [({"backend": "clip"}, "backend"), ({"grid": 0}, "grid"),
                                        ({"pooling": "max"}, "pooling"), ({"image_size": 7}, "image_size")])
def test_bad_params_are_quoted(bad, match):
    with pytest.raises(ConfigError, match=match):
        build(embed.EmbedParams, bad)
