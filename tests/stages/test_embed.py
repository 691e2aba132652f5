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


@pytest.mark.parametrize("backend", ["objects", "layout"])
def test_the_embedders_find_the_effector_by_the_configured_colours(backend):
    """A marker of another colour: found (and described) only with the colour model configured for
    it, which the runner copies from [stages.point] (tests/pipeline/test_run_keys.py)."""
    from pipeline.tracking.synthetic import episode
    from pipeline.tracking.effector import EffectorColours

    ep, gt, _ = episode("play", T=6)
    frames = ep.arrays["frames/external"][..., ::-1].copy()  # orange marker -> blue (RGB reversed)
    blue = EffectorColours(play_rgb=(0.0, 0.45, 1.0))
    ep2 = Artefact("episode", 1, {**ep.arrays, "frames/external": frames}, ep.meta)
    w = {"objects_effector_weight": 1.0} if backend == "objects" else {"effector_weight": 1.0}
    default = embed.run(embed.EmbedParams(backend=backend, **w), {"episode": ep2}).arrays["emb"][:, -2:]
    tuned = embed.run(embed.EmbedParams(backend=backend, effector=blue, **w), {"episode": ep2}).arrays["emb"][:, -2:]
    np.testing.assert_allclose(tuned * 128, gt, atol=1.0)  # (x / W, y / H): the blue marker
    assert np.abs(default * 128 - gt).max() > 3.0  # the default orange model does not find it


def test_the_effector_colours_defaults_are_the_point_stages():
    from pipeline.stages.point import PointParams
    from pipeline.tracking.effector import EffectorColours

    assert EffectorColours.of(PointParams()) == EffectorColours() == embed.EmbedParams().effector
