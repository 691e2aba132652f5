"""Why does the policy's slide_pot take 5x play's time? (issue 27, deliverable 3; dev seeds; sim state read for scoring only)

cook's first subtask takes the policy 118-214 steps where play's scripted primitive takes 30
(docs/findings/policy.md). This diagnostic splits an episode's slide into phases, for the HAND cook
adapters with their own voted cue (as `evaluate` runs them) and, on the same reset seeds, for the
scripted operator (sim.operator.Expert, play's primitive at the default style):

- ``near``: steps until the tool centre is first within 8 cm (xy) of the pot's centre: the travel;
- ``approach``: steps until the pot first moves (5 mm from where it started): reaching it;
- ``push``: from then until the slide detector fires (the pot within 4 cm of the burner);
- ``idle``: steps in which the tool centre moved under 3 mm (hovering), counted over the episode
  until the detector fired (or the horizon);
- ``wrong_way``: push steps in which the pot moved away from the burner.

    MUJOCO_GL=egl .venv/bin/python experiments/diag_slide_time.py --config configs/dev_cook_3000.toml \\
        [--store .hand/store] [--trials 10]

One JSON line per trial, then medians per arm (experiments/diag_slide_time.out).
"""
from __future__ import annotations

import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _dev_store import dev_parser, open_dev  # noqa: E402

MOVED_M, IDLE_M, NEAR_M = 0.005, 0.003, 0.08


def phases(pot_xy, stove_xy, tcp, done_at):
    """Per-step pot (T+1, 2), tcp (T+1, 3) positions and the detector's step -> the phase counts."""
    start = pot_xy[0]
    moved = np.nonzero(np.linalg.norm(pot_xy - start, axis=1) > MOVED_M)[0]
    t_contact = int(moved[0]) if len(moved) else None
    end = done_at if done_at is not None else len(tcp) - 1
    step = np.linalg.norm(np.diff(tcp[:end + 1], axis=0), axis=1)
    dist = np.linalg.norm(pot_xy - stove_xy, axis=1)
    wrong = 0 if t_contact is None else int((np.diff(dist[t_contact:end + 1]) > 0.002).sum())
    close = np.nonzero(np.linalg.norm(tcp[:, :2] - pot_xy, axis=1) < NEAR_M)[0]
    return {"near": int(close[0]) if len(close) else None, "approach": t_contact, "push": None if t_contact is None or done_at is None else done_at - t_contact,
            "done_at": done_at, "idle": int((step < IDLE_M).sum()), "wrong_way": wrong}


def main() -> None:
    ap = dev_parser(__doc__, "configs/dev_cook_3000.toml")
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--horizon", type=int, default=220)
    ap.add_argument("--trace", action="store_true", help="also print, every 10 steps, the tool centre's xy distance "
                    "to the pot's centre and its height, cm")
    a = ap.parse_args()

    import torch

    from pipeline.policy.envs import ENVS
    from pipeline.policy.io import load_policy
    from pipeline.policy.observation import observation
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.policy.train import torch_threads
    from pipeline.runner import DATASET
    from pipeline.stages.evaluate import goal_env
    from sim import layout as L
    from sim.operator import Expert
    from sim.tasks import DETECTORS

    d = open_dev(a.config, a.store, a.set, ["goal_vote.hand", "finetune.hand"])
    base, ep, plan, get = d.base, d.ep, d.plan, d.get
    stove = np.asarray(L.STOVE_XY)
    rows = {"scripted": [], "hand": []}

    def trace(env_world, act, reset, horizon):
        obs = reset()
        w = env_world()
        pot, tcp, done_at = [w.pos("pot")[:2].copy()], [w.tcp().copy()], None
        for t in range(horizon):
            obs = act(obs)
            w = env_world()
            pot.append(w.pos("pot")[:2].copy())
            tcp.append(w.tcp().copy())
            if DETECTORS["slide_pot"](w):
                done_at = t + 1
                break
        out = phases(np.array(pot), stove, np.array(tcp), done_at)
        if a.trace:
            p_, c_ = np.array(pot), np.array(tcp)
            out["xy_cm"] = np.round(np.linalg.norm(c_[:, :2] - p_, axis=1)[::10] * 100, 1).tolist()
            out["z_cm"] = np.round(c_[::10, 2] * 100, 1).tolist()
        return out

    print(f"# config {a.config}  base {plan.out['pretrain'][DATASET].output[:12]}  trial seeds "
          f"{ep.seed}..{ep.seed + a.trials - 1}  horizon {a.horizon}", flush=True)
    raw = ENVS.get(ep.env)(ep.image_size, ("external", "over_shoulder"))
    for i in range(a.trials):
        seed = ep.seed + i
        holder = {}

        def reset_s(seed=seed):
            o = raw.reset("slide_pot", seed)
            holder["ex"] = Expert(raw, seed)
            return o
        r = trace(lambda: raw.world, lambda o: raw.step(holder["ex"].act()), reset_s, a.horizon)
        rows["scripted"].append(r)
        print(json.dumps({"arm": "scripted", "trial": seed, **r}), flush=True)
    with torch_threads(1):
        for lid, oc in sorted(plan.out["finetune.hand"].items()):
            if not oc.output:
                continue
            model, norm = load_policy(base, get(oc.output))
            genv = goal_env(ENVS.get(ep.env)(ep.image_size, model.cfg.cameras), base, get(plan.out["goal_vote.hand"][lid].output))
            for i in range(a.trials):
                seed = ep.seed + i
                torch.manual_seed(ep.seed)
                runner = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first, ep.ensemble_gripper)
                runner.reset()
                r = trace(lambda: genv.scored.world, lambda o: genv.step(runner(observation(o))),
                          lambda seed=seed: genv.reset("cook", seed), a.horizon)
                rows["hand"].append(r)
                print(json.dumps({"arm": f"hand:{lid[:8]}", "trial": seed, **r}), flush=True)
    summ = {}
    for arm, rs in rows.items():
        med = lambda k: None if not [r[k] for r in rs if r[k] is not None] else float(np.median([r[k] for r in rs if r[k] is not None]))  # noqa: E731
        summ[arm] = {"trials": len(rs), "done": sum(r["done_at"] is not None for r in rs),
                     **{f"median_{k}": med(k) for k in ("near", "approach", "push", "done_at", "idle", "wrong_way")}}
    print(json.dumps({"summary": summ}))


if __name__ == "__main__":
    main()
