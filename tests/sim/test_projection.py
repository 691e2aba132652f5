"""Ground-truth pixels: projection of the tracked point vs a segmentation render."""
from __future__ import annotations

import mujoco
import numpy as np
import pytest

from sim.scene import SceneOptions
from sim.world import World

GEOM = int(mujoco.mjtObj.mjOBJ_GEOM)


def _segment(w: World, cam: str) -> np.ndarray:
    w.renderer.enable_segmentation_rendering()
    try:
        w.renderer.update_scene(w.data, camera=cam)
        return w.renderer.render()  # (H, W, 2): object id, object type
    finally:
        w.renderer.disable_segmentation_rendering()


@pytest.mark.parametrize("size", [128, 256])
def test_marker_projection_matches_segmentation_centre(size):
    w = World(SceneOptions(image_size=size))
    w.reset(np.random.default_rng(0))
    rng = np.random.default_rng(1)
    n = 0
    for _ in range(6):
        goal = np.array([rng.uniform(-0.15, 0.25), rng.uniform(0.22, 0.5), rng.uniform(0.05, 0.2)])
        for _ in range(8):
            w.act(np.clip(goal - w.tcp(), -0.04, 0.04), -1.0)
        gt = w.tracked_px()
        for cam in w.cameras:
            seg = _segment(w, cam)
            ys, xs = np.nonzero((seg[..., 0] == w.marker) & (seg[..., 1] == GEOM))
            px, visible = gt[cam]
            assert visible == (len(xs) > 0), (cam, px, len(xs))
            if len(xs) >= 6:  # pixel (col, row) has its centre at (col + 0.5, row + 0.5)
                centre = np.array([xs.mean() + 0.5, ys.mean() + 0.5])
                assert np.linalg.norm(centre - px) < 0.5, (cam, centre, px)
                n += 1
    assert n >= 8


def test_hand_point_lies_on_the_hand():
    from sim.handdemo import hand_demo

    b = hand_demo("press_button", seed=2, image_size=128)
    assert b.sim["visible/external"].mean() > 0.8
    w = World(SceneOptions(robot=False, image_size=128))  # re-run the first frame's pose to segment it
    w.reset(np.random.default_rng(2))
    px, vis = w.tracked_px()["external"]
    assert vis and np.allclose(px, b.sim["px/external"][0])
    seg = _segment(w, "external")
    names = {w.model.geom(int(seg[int(px[1]), int(px[0]), 0])).name}
    assert names <= {"hand_palm"}, names


def test_occluded_marker_is_not_visible():
    w = World(SceneOptions(image_size=64))
    w.reset(np.random.default_rng(0))
    w.data.geom_xpos[w.marker] = [0.0, 0.3, -0.05]  # under the table top (tracked_px reads geom_xpos)
    for cam, (_, vis) in w.tracked_px().items():
        assert not vis, cam
