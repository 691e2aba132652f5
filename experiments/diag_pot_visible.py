"""Can the colour features see the pot? Per kitchen object, the share of its pixels that fall in any
colour bin: the goal cue's and the colour pointer's (``pipeline.embedding.objects.colour_bins``) and
the policy's weight-free colour keypoints' (``pipeline.policy.model.colour_bins``), on the policy's
64 px views (issue 27: the base puts the carrot where a reset puts the pot, not where it is).

    MUJOCO_GL=egl .venv/bin/python experiments/diag_pot_visible.py [--trials 10] [--seed 10000]

Resets of ``put_object_in_pot`` at dev trial seeds, the external camera; which pixels are an
object's comes from MuJoCo's segmentation render (ground truth, for this diagnostic only), with the
grey pot (every stored log) and ``[sim] pot_colour = "teal"``. No policy, no store.
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

OBJECTS = ("pot", "lid", "carrot", "green_block", "red_block", "blue_block")
SIZE = 64  # px: the policy's view (PolicyConfig.image_size); frames are rendered at 128 and area-resized


def _body_masks(env, cam: str) -> dict[str, np.ndarray]:
    """object -> (128, 128) bool: the pixels whose geom belongs to that body (segmentation render)."""
    import mujoco

    w = env.world
    r = mujoco.Renderer(w.model, w.size, w.size)
    r.enable_segmentation_rendering()
    r.update_scene(w.data, camera=cam)
    seg = r.render()  # (H, W, 2): object id, object type
    r.close()
    geom = np.where(seg[..., 1] == int(mujoco.mjtObj.mjOBJ_GEOM), seg[..., 0], -1)
    body = np.where(geom >= 0, w.model.geom_bodyid[np.maximum(geom, 0)], -1)
    return {n: body == w.model.body(n).id for n in OBJECTS}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=10000)
    a = ap.parse_args()

    import cv2
    import torch

    from pipeline.embedding.objects import colour_bins as cue_bins
    from pipeline.policy.model import colour_bins as ck_bins
    from sim.env import KitchenEnv

    for colour in ("grey", "teal"):
        env = KitchenEnv(128, ("external",), pot_colour=colour)
        share = {n: [[], []] for n in OBJECTS}  # object -> [cue-bin share, keypoint-bin share] per trial
        for i in range(a.trials):
            obs = env.reset("put_object_in_pot", a.seed + i)
            masks = _body_masks(env, "external")
            small = cv2.resize(obs["frames"]["external"], (SIZE, SIZE), interpolation=cv2.INTER_AREA)
            cue = cue_bins(small) >= 0  # (64, 64)
            ck = ck_bins(torch.from_numpy(small).float() / 255.0).numpy() >= 0
            for n, m in masks.items():
                m64 = cv2.resize(m.astype(np.float32), (SIZE, SIZE), interpolation=cv2.INTER_AREA) > 0.5
                if m64.any():
                    share[n][0].append(float(cue[m64].mean()))
                    share[n][1].append(float(ck[m64].mean()))
        print(f"## pot_colour = {colour!r}: share of each object's pixels in a colour bin, median over "
              f"{a.trials} dev resets (seeds {a.seed}..{a.seed + a.trials - 1}), external camera at {SIZE} px")
        print("| object | goal cue / pointer bins | policy colour-keypoint bins |")
        print("|---|---|---|")
        for n, (c, k) in share.items():
            print(f"| {n} | {np.median(c):.2f} | {np.median(k):.2f} |" if c else f"| {n} | not in view | not in view |")
        print()


if __name__ == "__main__":
    main()
