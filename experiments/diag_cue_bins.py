"""Is the voted goal colour in view at evaluation? Per demo: its goal_vote colour, whether the first
frame of a few evaluation resets holds it, and which colour bins lie near the anchor instead.

Play frames reach the pipeline as JPEG; the evaluation env renders clean frames, so one object face
can land in another colour bin (objects.colour_bins) at evaluation than in the play logs the vote
was read from. Runs (cached) goal_vote for the config's demos.

    .venv/bin/python experiments/diag_cue_bins.py [--config configs/affordances.toml] [--seed 10000] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import os
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--seed", type=int, default=10000, help="first evaluation seed (dev: 10000)")
    ap.add_argument("--resets", type=int, default=3)
    ap.add_argument("--near", type=float, default=8.0, help="px around the anchor (at 128 px)")
    ap.add_argument("--set", nargs="*", default=[], help="config overrides, KEY=VALUE")
    a = ap.parse_args()

    import numpy as np

    from pipeline.embedding.objects import colour_bins
    from pipeline.policy.envs import make_env
    from pipeline.policy.goal import colour_centroid
    from pipeline.project import load_project
    from pipeline.runner import run
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false", *a.set])
    st = open_store(a.store)
    plan = run(st, cfg, ["goal_vote.hand"], echo=lambda m: None)
    env = make_env("kitchen", 128, ("external",), world=str(cfg.sim.get("world", "kitchen")))
    for lg in plan.logs["demo"]:
        g = Artefact.from_bytes(st.get(plan.out["goal_vote.hand"][lg.log_id].output))
        task, b, anchor = g.meta.get("task") or lg.path.stem, int(g.meta["colour_bin"]), g.meta.get("anchor")
        found, near = 0, Counter()
        for k in range(a.resets):
            frame = np.asarray(env.reset(lg.path.stem.split("_s")[0][5:], a.seed + k)["frames"]["external"])
            found += colour_centroid(frame, b) is not None
            if anchor is not None:
                x, y, r = int(anchor[0] * 128), int(anchor[1] * 128), int(a.near)
                near.update(int(v) for v in colour_bins(frame)[max(0, y - r):y + r + 1, max(0, x - r):x + r + 1].ravel() if v >= 0)
        print(f"{lg.path.stem:34s} voted bin {b:2d}: in view {found}/{a.resets}; bins near the anchor "
              f"{dict(near.most_common(4)) if near else '-'}")


if __name__ == "__main__":
    main()
