"""Does a base that sometimes does not see its finger angles open the gripper after a push? (issue 27; dev seeds)

After the slide the policy keeps the gripper shut and no pick starts (experiments/cook_transitions.py:
0 of 60 handovers). The fingers' own angles carry that shortcut, and hiding them in every frame made
the base worse (experiments/diag_finger_proprio.py). This is issue 27's middle road: a base
pretrained on the config's play data and settings where, in a seeded ``--drop`` share of the
frames, both finger angles read midway between shut and open (play's 5th and 95th percentiles) and
their velocities 0. It is scored on
cook_transitions' carrot cells (``put_object_in_pot`` from a reset, and from the scripted slide's
end), with the fingers as sensed and, as a second row, held at that reading throughout (the angles
"dropped" at run time too).

    MUJOCO_GL=egl .venv/bin/python experiments/diag_finger_dropout.py --config configs/dev_cook.toml \\
        --store .hand/store --base finger_drop_base.bin [--drop 0.3] [--trials 10]

``--base`` caches the pretrained base (an ``Artefact`` file). The pair to compare is
cook_transitions.out's row for the same config (``keep_s0``: the stored pretraining, seed 0).
Output: experiments/diag_finger_dropout.out.
"""
from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

from _dev_store import dev_parser, open_dev  # noqa: E402
from cook_transitions import OPEN_WITHIN, Handover  # noqa: E402
from diag_finger_proprio import ConstFingers  # noqa: E402
from oracle_cook import FINGERS  # noqa: E402


def main() -> None:
    ap = dev_parser(__doc__, "configs/dev_cook.toml")
    ap.add_argument("--base", required=True, help="cache file of the finger-dropout base")
    ap.add_argument("--drop", type=float, default=0.3, help="share of play frames whose finger angles are dropped")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--steps", type=int, default=0, help="pretraining steps (0: the config's; fewer for a smoke run)")
    a = ap.parse_args()

    import torch

    from pipeline.config import build
    from pipeline.policy.envs import ENVS
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner, rollout
    from pipeline.policy.train import torch_threads
    from pipeline.stages import pretrain
    from schemas.artefact import Artefact

    d = open_dev(a.config, a.store, a.set, ["ingest", "goal"])
    ep, plan = d.ep, d.plan
    play = [lg.log_id for lg in plan.logs["play"]]
    eps = {lid: d.get(plan.out["ingest"][lid].output) for lid in play}
    # the "unknown" reading: midway between shut and open (play's median is shut, 0, which would say "shut")
    angles = np.concatenate([np.asarray(e.arrays["joint_pos_rad"])[:, FINGERS] for e in eps.values()])
    median = ((np.percentile(angles, 5, 0) + np.percentile(angles, 95, 0)) / 2).astype(np.float32)
    path = Path(a.base)
    if path.exists():
        base = Artefact.from_bytes(path.read_bytes())
    else:
        rng = np.random.default_rng(0)
        dropped = {}
        for lid in sorted(eps):
            e = eps[lid]
            q = np.array(e.arrays["joint_pos_rad"], np.float32)
            v = np.array(e.arrays["joint_vel_rad_s"], np.float32)
            rows = rng.random(len(q)) < a.drop
            q[np.ix_(rows, FINGERS)] = median
            v[np.ix_(rows, FINGERS)] = 0.0
            dropped[lid] = Artefact(e.schema, e.version, {**e.arrays, "joint_pos_rad": q, "joint_vel_rad_s": v}, e.meta)
        pp = build(pretrain.PretrainParams, {**d.cfg.stage_params("pretrain"), **({"steps": a.steps} if a.steps else {})},
                   "stages.pretrain")
        t0 = time.perf_counter()
        base = pretrain.run(pp, {"episodes": dropped, "goals": {lid: d.get(plan.out["goal"][lid].output) for lid in play}})
        print(f"# pretrained the finger-dropout base ({pp.steps} steps, drop {a.drop}) in "
              f"{time.perf_counter() - t0:.0f} s", flush=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_bytes(base.to_bytes())
        tmp.replace(path)
    print(f"# config {a.config}  finger angles dropped to {median.round(4).tolist()} in {a.drop:.0%} of "
          f"{len(eps)} play logs' frames  trial seeds {ep.seed}..{ep.seed + a.trials - 1}", flush=True)
    model, norm = load_policy(base, None)
    with torch_threads(1):
        for fingers in ("sensed", "held"):
            for start in ("reset", "handover"):
                torch.manual_seed(ep.seed)
                runner = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first,
                                     ep.ensemble_gripper)
                inner = ENVS.get(ep.env)(ep.image_size, model.cfg.cameras)
                env = Handover(inner, 1, start)
                if fingers == "held":
                    env = ConstFingers(env, median)
                ok = opened = valid = 0
                for i in range(a.trials):
                    r = rollout(env, runner, "cook", ep.seed + i, 60)
                    if start == "handover" and not (env.env if fingers == "held" else env).prefix_ok:
                        continue
                    valid += 1
                    ok += int(r.success)
                    opened += int(bool((r.actions[:OPEN_WITHIN, 3] < 0).any()))
                inner.close() if hasattr(inner, "close") else None
                print(json.dumps({"fingers": fingers, "subtask": "put_object_in_pot", "start": start, "trials": valid,
                                  "success": ok, "opened_in_10": opened}), flush=True)


if __name__ == "__main__":
    main()
