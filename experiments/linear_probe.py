"""Linear probe: can the policy's weight-free inputs place the green block relative to the tool centre?

    .venv/bin/python experiments/linear_probe.py [--states 400]

Samples world states on dev evaluation seeds (sim/seeds.py): reset, then a random walk of the tool centre.
Per state: the colour-keypoint features of both 64 px views (pipeline.policy.model.colour_keypoints,
the policy's own weight-free token), the joint angles, and -- from sim state, for the probe's
inputs and targets only -- the tool-centre position and the block. A ridge regression from
[colour features + joint angles] and from [colour features + tool-centre position] to the block's
xy offset from the tool centre is fitted on 75% of the states and scored (mean error, cm) on the
rest. The reach success radius is 3 cm.

``--target door`` asks the same of the microwave door in the affordances world (sim/worlds.py): at
each reset of open_microwave (the door at 25-55 degrees, the arm at home), can the colour features
of the first frame give the door's angle (deg) and its handle's xy (cm)? Open fails where the door
starts at 25-34 degrees (docs/findings/affordances.md). ``--aqua-door`` renders the door in the colour
that was tried (sim.appearance.DOOR_AQUA), in this process only.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def ridge_error_cm(x: np.ndarray, y: np.ndarray, train: np.ndarray, lam: float = 1e-2) -> float:
    mu, sd = x[train].mean(0), x[train].std(0) + 1e-6
    z = np.c_[(x - mu) / sd, np.ones(len(x))]
    w = np.linalg.solve(z[train].T @ z[train] + lam * len(train) * np.eye(z.shape[1]), z[train].T @ y[train])
    test = np.setdiff1d(np.arange(len(x)), train)
    return float(np.linalg.norm(z[test] @ w - y[test], axis=1).mean() * 100)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--states", type=int, default=400)
    ap.add_argument("--size", type=int, default=64, help="px the views are resized to (the policy's)")
    ap.add_argument("--target", choices=("block", "door"), default="block")
    ap.add_argument("--aqua-door", action="store_true", help="--target door: the aqua door that was tried")
    args = ap.parse_args()
    if args.target == "door":
        return door_probe(args)

    import torch

    from pipeline.policy.model import colour_keypoints, resize_frames
    from sim.env import KitchenEnv
    from sim.seeds import DEV_EVAL_SEEDS

    env = KitchenEnv(128, ("external", "over_shoulder"))
    rng = np.random.default_rng(0)
    feats, joints, tcp, off = [], [], [], []
    seeds = iter(DEV_EVAL_SEEDS)
    while len(feats) < args.states:
        obs = env.reset("reach_green_block", next(seeds))
        drift = np.r_[rng.uniform(-0.03, 0.03, 2), rng.uniform(-0.02, 0.01)]  # a random heading per layout
        for i in range(16):  # a random walk across the workspace; the last 8 states are kept
            obs = env.step(np.r_[np.clip(drift + rng.normal(0, 0.01, 3), -0.04, 0.04), 1.0])
            if i < 8:
                continue
            views = np.stack([resize_frames(obs["frames"][c], args.size) for c in ("external", "over_shoulder")])
            feats.append(colour_keypoints(torch.from_numpy(views)).numpy().ravel())
            joints.append(obs["joint_pos_rad"])
            t = env.world.tcp()
            tcp.append(t)
            off.append(env.world.pos("green_block")[:2] - t[:2])
    f, q, p, y = (np.asarray(a, np.float64) for a in (feats, joints, tcp, off))
    n = len(f)
    train = rng.permutation(n)[: int(0.75 * n)]
    print(f"{n} states (dev seeds), block-minus-tool-centre xy error on held-out states, cm:")
    print(f"  colour features + joint angles       {ridge_error_cm(np.c_[f, q], y, train):.2f}")
    print(f"  colour features + tool-centre xyz     {ridge_error_cm(np.c_[f, p], y, train):.2f}")
    print(f"  colour features alone                 {ridge_error_cm(f, y, train):.2f}")
    print(f"  predict the mean offset (no inputs)   {ridge_error_cm(np.zeros((n, 1)), y, train):.2f}")


def door_probe(args) -> None:
    import torch

    from pipeline.policy.model import colour_keypoints, resize_frames
    from sim.env import KitchenEnv
    from sim.seeds import DEV_EVAL_SEEDS

    if args.aqua_door:
        import dataclasses

        import sim.worlds as worlds
        from sim.appearance import DOOR_AQUA
        worlds.WORLDS["affordances"] = dataclasses.replace(worlds.AFFORDANCES, door_rgba=DOOR_AQUA)
    env = KitchenEnv(128, ("external", "over_shoulder"), world="affordances")
    feats, deg, handle = [], [], []
    for seed in DEV_EVAL_SEEDS[: args.states]:
        obs = env.reset("open_microwave", int(seed))
        views = np.stack([resize_frames(obs["frames"][c], args.size) for c in ("external", "over_shoulder")])
        feats.append(colour_keypoints(torch.from_numpy(views)).numpy().ravel())
        deg.append(np.degrees(env.world.joint("microwave_door")))
        handle.append(env.world.grasp_point("microwave_door")[:2])
    f, d, h = np.asarray(feats, np.float64), np.asarray(deg, np.float64)[:, None], np.asarray(handle, np.float64)
    n = len(f)
    train = np.random.default_rng(0).permutation(n)[: int(0.75 * n)]
    look = "the aqua door" if args.aqua_door else "the world's dark door"
    print(f"{n} resets of open_microwave (dev seeds, {look}), door {d.min():.0f}-{d.max():.0f} deg; error on held-out resets:")
    for name, x in (("colour features", f), ("predict the mean (no inputs)", np.zeros((n, 1)))):
        print(f"  {name:30s} door angle {ridge_error_cm(x, d / 100, train):5.2f} deg   handle xy {ridge_error_cm(x, h, train):5.2f} cm")


if __name__ == "__main__":
    main()
