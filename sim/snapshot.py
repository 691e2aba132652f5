"""One rendered frame per camera (robot mid-task, and a hand demo) as PNGs, for the README."""
from __future__ import annotations

from pathlib import Path

import numpy as np


def snapshot(out: Path, image_size: int = 256, seed: int = 3) -> list[Path]:
    import cv2

    from sim.env import KitchenEnv
    from sim.handdemo import hand_demo
    from sim.operator import Expert

    out.mkdir(parents=True, exist_ok=True)
    env = KitchenEnv(image_size=image_size)
    env.reset("put_object_in_pot", seed)
    ex = Expert(env, seed)
    obs = env.obs()
    for _ in range(14):  # carrying the carrot
        obs = env.step(ex.act())
    paths = []
    for cam, img in obs["frames"].items():
        p = out / f"sim_{cam}.png"
        cv2.imwrite(str(p), np.ascontiguousarray(img[..., ::-1]))
        paths.append(p)
    b = hand_demo("put_lid_on_pot", seed, image_size=image_size)
    i = len(b.t_ns) // 2
    for cam, frames in b.frames.items():
        p = out / f"sim_hand_{cam}.png"
        cv2.imwrite(str(p), np.ascontiguousarray(frames[i][..., ::-1]))
        paths.append(p)
    return paths
