"""The scene compiles in every variant and keeps the colour rules trackers rely on."""
from __future__ import annotations

import colorsys

import mujoco
import numpy as np
import pytest

from pipeline.errors import ConfigError
from sim.appearance import GRIPPER_MARKER_GEOM, GRIPPER_MARKER_RGBA, HAND_GEOM_PREFIX, HAND_SKIN_RGBA
from sim.cameras import CAMERA_SPECS, shifted_pos
from sim.scene import SceneOptions, build_xml


def _model(**kw) -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(build_xml(SceneOptions(**kw)))


def _hue(rgba) -> float:
    return colorsys.rgb_to_hsv(*rgba[:3])[0] * 360


@pytest.mark.parametrize("kw", [{}, {"robot": False}, {"ood": True}, {"robot": False, "ood": True}])
def test_only_the_marker_is_orange_and_only_the_hand_is_skin(kw):
    m = _model(**kw)
    for g in range(m.ngeom):
        name, rgba = m.geom(g).name, m.geom_rgba[g]
        if m.geom_matid[g] >= 0:  # textured table (OOD): checked via its texture colours below
            continue
        h, s, v = colorsys.rgb_to_hsv(*rgba[:3])
        orange = 15 <= h * 360 <= 40 and s > 0.6 and v > 0.6
        assert orange == (name == GRIPPER_MARKER_GEOM), f"geom {name!r} rgba {rgba}"
        skin = np.abs(rgba[:3] - np.asarray(HAND_SKIN_RGBA[:3])).max() < 0.12
        assert skin == name.startswith(HAND_GEOM_PREFIX), f"geom {name!r} rgba {rgba}"
    assert 15 <= _hue(GRIPPER_MARKER_RGBA) <= 40


def test_robot_and_hand_variants():
    arm, hand = _model(), _model(robot=False)
    assert arm.nu == 8 and hand.nu == 0 and hand.nmocap == 1
    assert mujoco.mj_name2id(hand, mujoco.mjtObj.mjOBJ_GEOM, GRIPPER_MARKER_GEOM) == -1
    assert arm.vis.quality.shadowsize == 0 and arm.vis.quality.offsamples == 0


@pytest.mark.parametrize("axis", ["yaw", "pitch"])
def test_camera_shift_orbits_by_the_angle(axis):
    spec = CAMERA_SPECS["external"]
    tgt = np.asarray(spec.target)
    for deg in (10.0, 20.0, 30.0):
        a, b = np.asarray(spec.pos) - tgt, shifted_pos(spec, deg, axis) - tgt
        if axis == "yaw":
            ang = np.rad2deg(np.arctan2(b[1], b[0]) - np.arctan2(a[1], a[0]))
        else:
            ang = np.rad2deg(np.arctan2(b[2], np.hypot(*b[:2])) - np.arctan2(a[2], np.hypot(*a[:2])))
        assert ang == pytest.approx(deg, abs=1e-6)
        assert np.linalg.norm(b) == pytest.approx(np.linalg.norm(a))


def test_bad_camera_shift_is_rejected():
    with pytest.raises(ConfigError, match="axis must be"):
        shifted_pos(CAMERA_SPECS["external"], 10, "roll")
    with pytest.raises(ConfigError, match="elevation"):
        shifted_pos(CAMERA_SPECS["external"], 70, "pitch")


@pytest.mark.parametrize("ood", [0, 1, 2])
def test_orange_pixels_belong_to_the_marker_only(ood):
    from sim.world import World

    w = World(SceneOptions(ood=ood, image_size=96))
    w.reset(np.random.default_rng(4))
    for _ in range(4):
        w.act(np.array([0.03, 0.03, -0.03]), -1.0)
    rgb = w.render()
    w.renderer.enable_segmentation_rendering()
    for cam, img in rgb.items():
        w.renderer.update_scene(w.data, camera=cam)
        seg = w.renderer.render()[..., 0]
        hsv = np.array([colorsys.rgb_to_hsv(*(p / 255.0)) for p in img.reshape(-1, 3)])  # (H*W, 3)
        orange = (hsv[:, 0] * 360 >= 12) & (hsv[:, 0] * 360 <= 45) & (hsv[:, 1] > 0.5) & (hsv[:, 2] > 0.45)
        owners = set(seg.reshape(-1)[orange].tolist())
        assert owners <= {w.marker}, (cam, [w.model.geom(g).name for g in owners if g >= 0])
        assert w.marker in set(seg.reshape(-1).tolist())


def test_probe_variants_change_the_view_not_the_layout():
    from sim.world import World

    views = {}
    for key, kw in {"base": {}, "yaw": {"camera_shift_deg": 20.0}, "pitch": {"camera_shift_deg": 20.0, "axis": "pitch"},
                    "ood": {"ood": True}}.items():
        w = World(SceneOptions(robot=False, image_size=32, **kw))
        w.reset(np.random.default_rng(5))
        views[key] = (w.render()["external"].astype(int), w.tracked_px()["external"][0], w.pos("pot"))
    for key in ("yaw", "pitch", "ood"):
        assert np.abs(views[key][0] - views["base"][0]).mean() > 3, key
        assert np.allclose(views[key][2], views["base"][2], atol=1e-3), key  # same seed, same layout
    assert np.linalg.norm(views["yaw"][1] - views["base"][1]) > 1.0  # the hand point moves in the image


def test_the_test_ood_scene_differs_from_the_dev_one_in_texture_and_light():
    from sim.scene import OOD_LOOKS, SceneOptions, build_xml

    dev, test = build_xml(SceneOptions(ood=1)), build_xml(SceneOptions(ood=2))
    assert OOD_LOOKS[1][0] != OOD_LOOKS[2][0] and OOD_LOOKS[1][4] != OOD_LOOKS[2][4]  # texture kind, light colour
    assert 'builtin="checker"' in dev and 'builtin="gradient"' in test
    assert build_xml(SceneOptions(ood=True)) == dev  # True reads as the dev scene
    with pytest.raises(ValueError, match="ood must be"):
        build_xml(SceneOptions(ood=3))
