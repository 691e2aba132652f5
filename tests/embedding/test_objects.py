"""``objects`` embedder: describes the objects beside the effector, not the effector itself."""
from __future__ import annotations

import cv2
import numpy as np
import pytest

from pipeline.config import build
from pipeline.embedding import get_embedder
from pipeline.embedding.objects import N_HUE, colour_bins
from pipeline.errors import ConfigError
from pipeline.stages import embed
from schemas.artefact import Artefact

GREY = (110, 118, 128)  # table: below the saturation floor
YELLOW, GREEN, MAGENTA = (240, 225, 30), (30, 190, 50), (215, 50, 140)


def scene(objects: list[tuple[tuple[int, int], tuple[int, int, int]]], shift: tuple[int, int] = (0, 0)) -> np.ndarray:
    img = np.full((128, 128, 3), GREY, np.uint8)
    for (x, y), rgb in objects:
        cv2.rectangle(img, (x - 5 + shift[0], y - 5 + shift[1]), (x + 5 + shift[0], y + 5 + shift[1]), rgb, -1)
    return img


def robot(img: np.ndarray, x: int, y: int) -> np.ndarray:
    img = img.copy()
    cv2.line(img, (10, 10), (x, y - 4), (30, 30, 36), 6)  # dark arm: below the saturation floor
    cv2.circle(img, (x, y), 3, (255, 115, 0), -1)  # the orange marker
    return img


def hand(img: np.ndarray, x: int, y: int, sleeve: bool = True) -> np.ndarray:
    img = img.copy()
    if sleeve:
        cv2.line(img, (0, 0), (x - 6, y - 5), (50, 76, 140), 7)  # the blue sleeve, up to the wrist
    cv2.ellipse(img, (x, y), (8, 6), 0, 0, 360, (255, 239, 188), -1)  # the lit back of the palm
    return img


def emb(frames: list[np.ndarray], kind: str, **kw) -> np.ndarray:
    ep = Artefact("episode", 1, {"frames/external": np.stack(frames), "t_ns": np.arange(len(frames), dtype=np.int64)},
                  {"kind": kind, "cameras": ["external"]})
    art = embed.run(embed.EmbedParams(backend="objects", **kw), {"episode": ep})
    assert art.meta["backend"] == "objects" and art.meta["pooling"].startswith("effector")
    return art.arrays["emb"]


def d2(a: np.ndarray, b: np.ndarray) -> float:
    return float(((a - b) ** 2).sum())


def test_same_object_beside_robot_or_hand_is_close_another_object_is_far():
    by_button = scene([((70, 80), YELLOW), ((20, 110), GREEN)])
    by_block = scene([((70, 80), GREEN), ((20, 110), YELLOW)])
    r = emb([robot(by_button, 70, 66), robot(by_block, 70, 66)], "play")
    h = emb([hand(by_button, 70, 66), hand(by_block, 70, 66)], "hand")
    assert r.shape == h.shape == (2, 2 * (2 * N_HUE + 1) + 2)
    np.testing.assert_allclose(r[:, -2:], [[70 / 128 * 2, 66 / 128 * 2]] * 2, atol=0.03)  # effector found
    np.testing.assert_allclose(h[:, -2:], r[:, -2:], atol=0.05)
    same, other = d2(r[0], h[0]), d2(r[0], h[1])
    assert other > 10 * same and other > 0.5, (same, other)
    assert d2(r[0], r[1]) > 10 * same


def test_sleeve_and_skin_are_masked_out():
    bg = scene([((70, 80), YELLOW)])
    with_sleeve, bare = emb([hand(bg, 64, 62), hand(bg, 64, 62, sleeve=False)], "hand")
    assert d2(with_sleeve, bare) < 1e-3
    # an object colour under the (masked) hand pixels does not count; only what is beside it
    idx = colour_bins(hand(bg, 64, 62))
    assert (idx[62, 64] == 2 * N_HUE) or idx[62, 64] == -1  # the bright palm is white or not an object colour


def test_window_is_relative_to_the_effector_and_ignores_far_objects():
    bg = scene([((70, 80), YELLOW)])
    base = emb([robot(bg, 70, 66)], "play", objects_effector_weight=0.0)[0]
    moved = emb([robot(scene([((70, 80), YELLOW)], shift=(8, 5)), 78, 71)], "play", objects_effector_weight=0.0)[0]
    far = emb([robot(scene([((70, 80), YELLOW), ((120, 5), MAGENTA)]), 70, 66)], "play",
              objects_effector_weight=0.0)[0]
    assert d2(base, moved) < 0.02  # the whole view moved: the effector's neighbourhood did not change
    assert d2(base, far) < 0.02
    assert (base[-2:] == 0).all()


def test_registered_and_default():
    assert embed.EmbedParams().backend == "objects"
    e = get_embedder("objects")(embed.EmbedParams(objects_sigmas_px=(5.0, 10.0, 20.0)))
    assert e.dim == 3 * (2 * N_HUE + 1) + 2


@pytest.mark.parametrize("bad, match", [({"objects_sigmas_px": []}, "objects_sigmas_px"),
                                        ({"objects_sigmas_px": [10.0, -1.0]}, "objects_sigmas_px"),
                                        ({"objects_effector_weight": -1.0}, "objects_effector_weight")])
def test_bad_params_are_quoted(bad, match):
    with pytest.raises(ConfigError, match=match):
        build(embed.EmbedParams, bad)


def test_a_window_far_from_any_colour_is_near_zero_unless_it_asks_for_the_nearest_colour():
    from pipeline.embedding.objects import window_histogram

    img = np.full((32, 32, 3), 120, np.uint8)  # grey: no object colour
    img[2:5, 2:5] = (30, 200, 40)  # a green object far from the window at (28, 28)
    idx = colour_bins(img)
    yy, xx = np.mgrid[0:32, 0:32]
    d2 = (xx - 28.0) ** 2 + (yy - 28.0) ** 2
    h = window_histogram(idx, d2, 2.0)
    near = window_histogram(idx, d2, 2.0, nearest=True)
    green = int(colour_bins(np.full((1, 1, 3), (30, 200, 40), np.uint8))[0, 0])
    assert np.linalg.norm(h) < 1e-3  # the epsilon in the norm: almost no colour, almost nothing
    assert int(np.argmax(near)) == green and np.isclose(np.linalg.norm(near), 1.0)
    np.testing.assert_allclose(window_histogram(idx, d2 * 0, 2.0, nearest=True), window_histogram(idx, d2 * 0, 2.0),
                               rtol=1e-5)  # a window full of colour is the same either way
    assert not window_histogram(colour_bins(np.full((8, 8, 3), 120, np.uint8)), d2[:8, :8], 2.0, nearest=True).any()
