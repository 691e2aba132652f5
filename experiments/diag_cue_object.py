"""What does the cue's colour do in the frames while a cook subtask is done? (issue 27; dev seeds, no policy)

The "moved" sequencer (pipeline/policy/sequencer.py) counts a pause only once the active subtask's
cue colour, the piece nearest where the cue was when the subtask began, has moved ``moved_frac``
image widths. On dev cook seeds it never moved on at 0.03 (experiments/sequencer_moved.out). This
harness shows why, with the scripted operator (sim/primitives.py) doing each cook subtask in turn
from dev trial resets, at evaluation's render size (128 px) and camera (external):

- per step, for the subtask's play colour (``oracle_cook.PLAY_BINS``: slide 0, the burner; carrot
  30/33; lid 22; knob 36): the located piece's shift from where it was at the subtask's first
  step (image widths) and its visible area over the first step's (``area``);
- ``touch``: the first step at which the subtask's object moved in the simulator (ground truth,
  here only to split the subtask into before and after the contact), ``done``: the detector's step;
- before the touch, the largest shift and the smallest and largest area ratio (what the arm's own
  occlusion does), and at the done step the same two signals (what doing the subtask does).

    MUJOCO_GL=egl .venv/bin/python experiments/diag_cue_object.py [--trials 10] [--seed 10000]

``--policy`` instead runs HAND (its cook adapters, with ``[stages.goal_vote] sequence = "moved"``,
moved_frac 0.05) on the dev cook demos and says, per trial, at which step the "moved" sequencer
began watching the slide's cue piece, how many pixels it had, and which scene body's projected
position is nearest it (the sim is read for that label only, after the fact):

    MUJOCO_GL=egl .venv/bin/python experiments/diag_cue_object.py --policy --store STORE \
        --config configs/dev_cook_3000.toml --trials 5

Output: experiments/diag_cue_object.out.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

from sim.seeds import split_of  # noqa: E402

MOVED = {"slide_pot": "pot", "put_object_in_pot": "carrot", "put_lid_on_pot": "lid", "turn_knob": None}


def piece(frame: np.ndarray, bins, near: np.ndarray | None):
    """-> (centroid (2,) / size, area px) of the piece of any of ``bins`` nearest ``near``, or (None, 0)."""
    import cv2

    from pipeline.embedding.objects import colour_bins

    cb = colour_bins(frame)
    best = (None, 0, np.inf)
    h, w = frame.shape[:2]
    for b in bins:
        mask = (cb == b).astype(np.uint8)
        n, lab = cv2.connectedComponents(mask, connectivity=8)
        for i in range(1, n):
            ys, xs = np.nonzero(lab == i)
            if len(xs) < 3:
                continue
            c = np.array([(xs.mean() + 0.5) / w, (ys.mean() + 0.5) / h])
            d = 0.0 if near is None else float(np.min(np.hypot(xs + 0.5 - near[0] * w, ys + 0.5 - near[1] * h)))
            if d < best[2]:
                best = (c, len(xs), d)
    return best[0], best[1]


BODIES = ("pot", "lid", "carrot", "stove", "knob", "button", "microwave", "red_block", "green_block", "blue_block")


def watched_by_policy(a) -> None:
    """The ``--policy`` part (module doc)."""
    import torch

    from pipeline.config import build
    from pipeline.policy.io import load_policy
    from pipeline.policy.locate import colour_piece
    from pipeline.policy.observation import observation
    from pipeline.policy.rollout import ChunkRunner
    from pipeline.policy.sequencer import MovedSequencer
    from pipeline.project import load_project
    from pipeline.runner import DATASET, run
    from pipeline.stages import evaluate
    from schemas.artefact import Artefact
    from sim.cameras import CAMERA_SPECS, project
    from sim.env import KitchenEnv
    from stores import open_store

    sets = ["run.viz=false", "stages.goal_vote.sequence=moved", "stages.goal_vote.moved_frac=0.05"]
    cfg = load_project(a.config, sets)
    st = open_store(a.store)
    plan = run(st, cfg, ["pretrain", "finetune.hand", "goal_vote.hand"], echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    ep = build(evaluate.EvaluateParams, cfg.stage_params("evaluate"), "stages.evaluate")
    if split_of(int(ep.seed), "eval") != "dev":
        raise SystemExit(f"--config evaluates on seed {ep.seed}: this diagnostic runs on dev seeds only")
    print("# --policy: HAND's cook adapters, sequence moved (0.05), base 0, dev trials; the body nearest the watched piece "
          "is the projected body origin nearest it (px at the render size)")
    for lg in plan.logs["demo"]:
        goal = get(plan.out["goal_vote.hand"][lg.log_id].output)
        model, norm = load_policy(base, get(plan.out["finetune.hand"][lg.log_id].output))
        torch.manual_seed(ep.seed)
        torch.set_num_threads(1)
        raw = KitchenEnv(image_size=ep.image_size, cameras=model.cfg.cameras)
        env = evaluate.goal_env(raw, base, goal)
        act = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first, ep.ensemble_gripper)
        for seed in range(ep.seed, ep.seed + a.trials):
            began = []
            obs = env.reset("cook", seed)
            act.reset()
            seq = env.sequencer
            assert isinstance(seq, MovedSequencer), "the config's goal_vote sets no moved sequencer"
            for t in range(ep.horizon or raw.max_steps()):
                was = seq.watching
                obs = env.step(act(observation(obs)))
                if seq.watching and not was:  # the step at which watching began, and the piece then
                    frame = np.asarray(obs["frames"][seq.camera])
                    _, area = colour_piece(frame, int(seq.subgoals[seq.k]["colour_bin"]), seq.start)
                    began.append((seq.t, seq.k, seq.start.copy(), area))
                if began or env.success():
                    break
            w = raw.world
            if not began:
                print(f"demo {lg.log_id[:8]} seed {seed}: never watched in {t + 1} steps")
                continue
            step, k, start, area = began[0]
            cid = w.model.camera(env.camera).id
            pts, _ = project(w.data.cam_xpos[cid], w.data.cam_xmat[cid].reshape(3, 3), CAMERA_SPECS[env.camera].fovy_deg,
                             w.size, w.size, np.array([w.pos(b) for b in BODIES]))
            d = np.hypot(*(pts - start * w.size).T)
            near = sorted(zip(d, BODIES))[:2]
            print(f"demo {lg.log_id[:8]} seed {seed}: watching subtask {k} from step {step}, piece {area} px at "
                  f"{np.round(start * w.size, 1).tolist()} px; nearest bodies " + ", ".join(f"{b} {v:.1f} px" for v, b in near))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--seed", type=int, default=10000, help="first dev trial seed (sim/seeds.py)")
    ap.add_argument("--size", type=int, default=128)
    ap.add_argument("--policy", action="store_true", help="the HAND part (module doc)")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--config", default="configs/dev_cook_3000.toml")
    a = ap.parse_args()
    if a.policy:
        return watched_by_policy(a)

    from experiments.oracle_cook import PLAY_BINS
    from pipeline.policy.envs import make_env
    from sim.operator import Driver, Style
    from sim.primitives import ALL_PRIMITIVES
    from sim.tasks import COOK_SUBTASKS

    if split_of(a.seed, "eval") != "dev" or split_of(a.seed + a.trials - 1, "eval") != "dev":
        raise SystemExit(f"--seed {a.seed}: this diagnostic runs on dev trial seeds only")
    env = make_env("kitchen", a.size, ("external",), "kitchen")
    rows = {name: [] for name in COOK_SUBTASKS}
    for seed in range(a.seed, a.seed + a.trials):
        obs = env.reset("cook", seed)
        rng = np.random.default_rng(seed)
        drv = Driver(env.world, rng, Style())
        for k, name in enumerate(COOK_SUBTASKS):
            frame = np.asarray(obs["frames"]["external"])
            start, area0 = piece(frame, PLAY_BINS[name], None)
            obj = MOVED[name]
            pos0 = None if obj is None else env.world.pos(obj).copy()
            trace, touch, done = [], None, None
            for i, (target, grip) in enumerate(ALL_PRIMITIVES[name](env.world, rng)):
                if i >= 80:
                    break
                obs = env.step(drv.action(target, grip))
                c, area = piece(np.asarray(obs["frames"]["external"]), PLAY_BINS[name], start)
                shift = None if c is None or start is None else float(np.hypot(*(c - start)))
                trace.append((shift, area / area0 if area0 else None))
                if touch is None and obj is not None and np.linalg.norm(env.world.pos(obj) - pos0) > 0.005:
                    touch = i
                if done is None and env.tracker.done[k]:
                    done = i
            before = trace[:touch] if touch is not None else trace
            sh = [s for s, _ in before if s is not None]
            ar = [r for _, r in before if r is not None]
            at = trace[done] if done is not None else (None, None)
            rows[name].append({"seed": seed, "start_area_px": int(area0), "touch": touch, "done": done,
                               "before_max_shift": max(sh) if sh else None,
                               "before_area": [min(ar), max(ar)] if ar else None,
                               "done_shift": at[0], "done_area": at[1]})
    print(f"# scripted operator, cook from dev trial resets {a.seed}-{a.seed + a.trials - 1}, {a.size} px, external camera; "
          "shift in image widths, area = visible piece / its area at the subtask's first step")
    for name, rs in rows.items():
        def med(key, f=lambda v: v):
            v = [f(r[key]) for r in rs if r[key] is not None]
            return None if not v else round(float(np.median(v)), 3)
        print(f"{name}: colour {PLAY_BINS[name]}, start area {med('start_area_px')} px; done in {sum(r['done'] is not None for r in rs)}/{len(rs)}; "
              f"before the touch: largest shift median {med('before_max_shift')} (max {max((r['before_max_shift'] or 0) for r in rs):.3f}), "
              f"area ratio range median [{med('before_area', lambda v: v[0])}, {med('before_area', lambda v: v[1])}]; "
              f"at done: shift median {med('done_shift')} (min {min((r['done_shift'] for r in rs if r['done_shift'] is not None), default=None)}), "
              f"area ratio median {med('done_area')}")
    print(json.dumps(rows))


if __name__ == "__main__":
    main()
