"""The kitchen (default) world is byte-for-byte what the stored benchmark and `make demo` were made with.

The digests below were computed with the code at commit a3a8854 (before the affordances world):
the scene XML, one default play episode's actions, joint states, labels and ground truth, and one
hand demo's. A change that draws one more random number, moves an object or relabels a frame in
the default path breaks them. Images are left out (they follow from the state; renderers differ).
"""
from __future__ import annotations

import hashlib
import json

import numpy as np

# MuJoCo's contact solver rounds differently on different CPUs (its SIMD paths), so a play episode's
# states, which the scripted operator closes the loop on, have one digest per kind of machine. Each
# entry was computed from a3a8854's code on one kind; a new kind of machine adds its own, once it is
# shown that the code did not change (`git stash` or a clean clone of a landed commit fails alike).
PLAY_S3_40_ON_OTHER_CPUS = {
    "f896728f80fb8231c1d24fd397e9dbf08ba8e769461bd29cc772785a1f0115b5",  # AMD EPYC with AVX-512 (2026-12-25; HEAD 3dfc236 alike)
}

A3A8854 = {
    "xml_robot": "5e70a2a08cf4bc7f2a5203f8d23cb36017a0f112a01cf36816606f32641fe900",
    "xml_hand": "726cdcc3821a188597435bc673d3f6698d7809aea65963f77507db120fc2f9bf",
    "play_s3_40": "69ff3a900742677365a8bf7d44be5d5a66a772d91754edd2a50d82339706325c",
    "hand_close_1000": "ee293f887364e63037684d65baef4ab81ea8872fa6cfc82284137ed68be8aa6e",
}


def _digest(b) -> str:
    m = hashlib.sha256()
    for k in ("action", "joint_pos_rad", "joint_vel_rad_s"):
        a = getattr(b, k)
        if a is not None:
            m.update(np.ascontiguousarray(a, np.float64).tobytes())
    for k in sorted(b.sim):
        m.update(k.encode())
        m.update(np.ascontiguousarray(b.sim[k], np.float64).tobytes())
    m.update(json.dumps(list(b.sim_labels)).encode())
    m.update(json.dumps(b.extra.get("scene"), sort_keys=True).encode())
    m.update(json.dumps(b.metadata, sort_keys=True).encode())
    return m.hexdigest()


def test_default_scene_xml_is_unchanged():
    from sim.scene import SceneOptions, build_xml

    sha = lambda s: hashlib.sha256(s.encode()).hexdigest()  # noqa: E731
    assert sha(build_xml(SceneOptions())) == A3A8854["xml_robot"]
    assert sha(build_xml(SceneOptions(robot=False))) == A3A8854["xml_hand"]


def test_default_play_episode_is_unchanged():
    from sim.play import play_episode

    got = _digest(play_episode(3, 40, image_size=16))
    assert got in {A3A8854["play_s3_40"], *PLAY_S3_40_ON_OTHER_CPUS}, (
        f"the default play episode changed (digest {got}). If no code in sim/ changed, this is a new kind of "
        "machine: check that a clean clone of the last landed commit gives the same digest here, then add it "
        "to PLAY_S3_40_ON_OTHER_CPUS with the CPU's name")


def test_default_hand_demo_is_unchanged():
    from sim.handdemo import hand_demo

    assert _digest(hand_demo("close_microwave", seed=1000, image_size=16)) == A3A8854["hand_close_1000"]
