"""Why HAND's reach fails in closed loop: the tool centre's path relative to the green block.

Loads the base and the HAND adapter for the dev reach demo from a store that ran
`experiments/policy_dev.py` (configs/dev.toml), rolls out dev trial seeds and prints, per trial, the
tool centre's height above the block top and its xy distance at every step, plus where it
stalls: the phase the policy sticks in (``hover``: within 3 cm xy, 5-11 cm above the top, i.e.
the play reach's via point 10 cm above the block, where the play retreat also ends in a pause), and
how close it came to each block while low (< 4 cm above the block top): a reach to a distractor
block (``touch_block`` in the play data) shows as a small red or blue distance.

    MUJOCO_GL=egl .venv/bin/python experiments/diag_reach_rollout.py --store .hand/store [--trials 10]
"""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


OTHERS = ("red_block", "blue_block")  # the distractors touch_block reaches to


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    ap.add_argument("--policy", choices=("hand", "base"), default="hand")
    a = ap.parse_args()

    import numpy as np
    import torch

    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages.evaluate import EvaluateParams
    from schemas.artefact import Artefact
    from sim import layout as L
    from sim.env import KitchenEnv
    from stores import open_store

    cfg = load_project(a.config, ["dataset.probe=[]", "run.viz=false"] + a.sets)
    st = open_store(a.store)
    plan = status(st, cfg, ["finetune.hand"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    adapter = None
    for lid, oc in plan.out["finetune.hand"].items():
        if oc.output and get(oc.output).meta.get("task") == "reach_green_block":
            adapter = get(oc.output)
    if adapter is None and a.policy == "hand":
        raise SystemExit("no HAND reach adapter in the store: run experiments/policy_dev.py first")
    ep = EvaluateParams(**cfg.stage_params("evaluate"))
    torch.manual_seed(ep.seed)
    torch.set_num_threads(1)
    env = KitchenEnv(image_size=ep.image_size, cameras=("external", "over_shoulder"))
    model, norm = load_policy(base, adapter if a.policy == "hand" else None)
    act = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first, ep.ensemble_gripper)
    stalls = []
    for i in range(a.trials):
        seed = ep.seed + i
        obs = env.reset("reach_green_block", seed)
        act.reset()
        rows, ok = [], False
        for t in range(60):
            tcp, blk = env.world.tcp(), env.world.pos("green_block")
            rows.append((float(np.linalg.norm(tcp[:2] - blk[:2])), float(tcp[2] - blk[2] - L.BLOCK_HALF_M),
                         *(float(np.linalg.norm(tcp[:2] - env.world.pos(o)[:2])) for o in OTHERS)))
            obs = env.step(act(obs))
            if env.success():
                ok = True
                break
        xy, z, *others = np.array(rows).T * 100  # cm
        low = z < 4  # where it went down to block height
        near = {o.split("_")[0]: float(d[low].min()) if low.any() else float("nan") for o, d in zip(OTHERS, others)}
        hover = int(((xy < 3) & (z > 5) & (z < 11)).sum())
        stalls.append(hover)
        print(f"trial {seed}: {'SUCCESS' if ok else 'fail   '} steps {len(rows):2d}  min xy {xy.min():4.1f} cm  "
              f"min z-gap {z.min():4.1f} cm  low: green {xy[low].min() if low.any() else float('nan'):4.1f} "
              + " ".join(f"{k} {v:4.1f}" for k, v in near.items()) + f" cm  hovering {hover:2d}  z path " +
              " ".join(f"{v:.0f}" for v in z[::3]))
    print(f"mean steps hovering (xy < 3 cm, 5-11 cm above the top): {np.mean(stalls):.1f}")


if __name__ == "__main__":
    main()
