"""Is a subtask-done signal what `cook` lacks? An oracle run (issue 11; dev seeds; ground truth).

HAND's cook adapters finish the first subtask, `slide_pot`, in about two trials of three and never
the second (docs/findings/policy.md): the goal cue keeps pointing at the pot. This diagnostic
hands the policy what a perfect sequencer would: whenever the sim's own subtask detector fires
(ground truth, never a method input), the cue moves to the next subtask's object. If cook then
completes, the missing piece is a done signal; if the later subtasks fail with a perfect cue, the
policy cannot do them and no sequencer will help.

Cue modes (all (x, y) / size in the external camera, where play's goal cue lives):
- ``object``: the projection of the point the tool centre must reach (sim.blind.target_point: the
  pot, the carrot's and the lid's grasp points, the knob's lever);
- ``place``: as ``object``, but a pick-and-place points at the pot, where it puts the thing down
  (play's cue rule reads the colour at the contact point in a sub-trajectory's second half, which
  for a pick-and-place is the place);
- ``piece``: play's own cue rule: the piece of the subtask's play colour (``PLAY_BINS``) nearest
  that projected point, located in the frame where the subtask starts; the first subtask keeps the
  evaluation's cue (the method's, from goal_vote);
- ``stored``: the stored evaluation's fixed cue (the goal_vote colour's piece): the control, which
  must reproduce the stored cook progress.

Each later subtask is also run on its own (``--standalone``: the episode is that primitive, 60 steps,
from the same reset states), with the ``object`` and ``place`` cues, for the base and the adapters.

    MUJOCO_GL=egl .venv/bin/python experiments/oracle_cook.py \
        --store .hand/store --config configs/dev_benchmark.toml --trials 10

(run from the root of the clone that ran `make benchmark`, so ``--store`` is its store)

The last line is a JSON summary. Output of the run reported in docs/findings/policy.md:
experiments/oracle_cook.out § dev.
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

PLACE_ON_POT = ("put_object_in_pot", "put_lid_on_pot")
FINGERS = [6, 7]  # joint_pos_rad entries of the two fingers (sim.JOINT_NAMES)
# The colour bins play's goal cue takes for each cook primitive (stage goal: the tip colour at the
# sub-trajectory's contact, which for a pick-and-place is the picked object). Counted over the 80
# play logs' sub-trajectories by their ground-truth label (most common bins: slide_pot 0 in 34 of 47,
# put_object_in_pot 30 / 33 in 19 of 38, put_lid_on_pot 22 in 44 of 55, turn_knob 36 in 42 of 46).
PLAY_BINS = {"slide_pot": (0,), "put_object_in_pot": (30, 33), "put_lid_on_pot": (22,), "turn_knob": (36,)}


def with_fingers(obs: dict, fingers) -> dict:
    """``obs`` with the fingers' joint angles (proprio ``joint_pos_rad``) read as ``fingers`` (2,)."""
    q = np.array(obs["joint_pos_rad"], np.float32)
    q[FINGERS] = fingers
    return {**obs, "joint_pos_rad": q}


class OracleCue:
    """Wraps a GoalEnv: after each step, if the sim's tracker moved on to a new subtask, the cue
    becomes that subtask's point (``mode``); ``stored`` keeps the GoalEnv's own cue."""

    def __init__(self, genv, mode: str):
        self.genv, self.mode = genv, mode
        self.k, self.cue = -1, None
        self.open_steps = 0
        self.open_proprio, self.reset_fingers = False, None

    def _cue(self):
        from sim.blind import target_point
        from sim.cameras import CAMERA_SPECS, project

        env = self.genv.scored
        w, subs = env.world, env.tracker.task.subtasks
        k = next((i for i, d in enumerate(env.tracker.done) if not d), len(subs) - 1)
        name = subs[k]
        pt = w.pos("pot") if self.mode == "place" and name in PLACE_ON_POT else target_point(w, name)
        m, d = w.model, w.data
        cid = m.camera(self.genv.camera).id
        px, _ = project(d.cam_xpos[cid], d.cam_xmat[cid].reshape(3, 3), CAMERA_SPECS[self.genv.camera].fovy_deg,
                        w.size, w.size, np.asarray(pt)[None])
        return k, name, np.clip(px[0] / w.size, 0, 1).astype(np.float32)

    def _sub(self, name: str) -> dict:
        """The trace of subtask ``name`` (after the first): closest approach, what was held, the cue,
        gripper steps."""
        return self.trace.setdefault(name, {"min_xy_cm": 1e9, "z_cm_then": None, "held": set(), "cue_px": None})

    def _trace(self, k: int, name: str, object_xy) -> None:
        """Scoring-side trace of the episode: when each subtask was done; after the first, how near
        the tool centre came to the next subtask's object (``object_xy``: where it projects, / size)
        and what it held."""
        from sim.blind import target_point
        env = self.genv.scored
        w, t = env.world, env.t
        if k != self.k and self.k >= 0:
            self.trace["done_at"].append(t)
        if k >= 1:
            tcp, goal = w.tcp(), target_point(w, name)
            dxy = float(np.linalg.norm(tcp[:2] - goal[:2]))
            tr = self._sub(name)
            if dxy * 100 < tr["min_xy_cm"]:
                tr["min_xy_cm"], tr["z_cm_then"] = round(dxy * 100, 1), round(float(tcp[2] - goal[2]) * 100, 1)
            if w.held:
                tr["held"].add(w.held)
            tr["cue_px"] = [round(float(v) * w.size, 1) for v in self.genv.target]
            tr["object_px"] = [round(float(v) * w.size, 1) for v in object_xy]

    def _apply(self, obs, first: bool):
        from pipeline.policy.goal import GOAL_KEY, colour_centroid
        k, name, pt = self._cue()
        self._trace(k, name, pt)
        if self.mode == "stored":
            self.k = k
            return obs
        if self.mode != "piece":
            self.cue = pt
        elif first and name == self.genv.scored.tracker.task.subtasks[0] and self.genv.scored.task == "cook":
            self.cue = self.genv.target.copy()  # the first subtask: the evaluation's own cue
        elif k != self.k:  # a new subtask: play's rule, located once in the frame where it starts
            frame = np.asarray(obs["frames"][self.genv.camera])
            found = [c for b in PLAY_BINS[name] if (c := colour_centroid(frame, b, pt)) is not None]
            self.cue = min(found, key=lambda c: float(np.hypot(*(c - pt)))) if found else pt
        self.k = k
        self.genv.target = self.cue
        if self.k >= 1 and name in self.trace:
            self.trace[name]["cue_px"] = [round(float(v) * self.genv.scored.world.size, 1) for v in self.cue]
        return {**obs, GOAL_KEY: self.cue.copy()}

    def reset(self, task, seed, *a, **kw):
        self.k, self.trace = -1, {"done_at": []}
        obs = self._apply(self.genv.reset(task, seed, *a, **kw), True)
        self.reset_fingers = np.array(obs["joint_pos_rad"], np.float32)[FINGERS]
        return obs

    def _proprio(self, obs):
        """Intervention (diagnosis): after the first subtask, the fingers' joint angles read as at reset."""
        if self.open_proprio and self.k >= 1 and self.reset_fingers is not None:
            return with_fingers(obs, self.reset_fingers)
        return obs

    def step(self, action):
        a = np.array(action, np.float64)
        if self.k >= 1:
            tr = self._sub(self.genv.scored.tracker.task.subtasks[self.k])
            tr["closed_steps"] = tr.get("closed_steps", 0) + int(a[3] > 0)
            tr["steps"] = tr.get("steps", 0) + 1
            if tr["steps"] <= self.open_steps:  # intervention (diagnosis): open the gripper as the subtask starts
                a[3] = -1.0
        return self._proprio(self._apply(self.genv.step(a), False))

    def __getattr__(self, name):
        return getattr(self.genv, name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store", help="the store `make benchmark` built")
    ap.add_argument("--config", default="configs/dev_benchmark.toml")
    ap.add_argument("--trials", type=int, default=10, help="trials per adapter (dev seeds from [stages.evaluate] seed)")
    ap.add_argument("--modes", nargs="+", default=["stored", "piece"])
    ap.add_argument("--standalone", action="store_true", help="also run each later subtask as its own episode")
    ap.add_argument("--policies", nargs="+", default=["hand", "base"])
    ap.add_argument("--newest-gripper", action="store_true", help="take the gripper command from the newest chunk "
                    "prediction instead of the temporal ensemble's average (evaluate's ensemble_gripper = false)")
    ap.add_argument("--demos", type=int, default=0, help="the first N cook demos only (0: all)")
    ap.add_argument("--horizon", type=int, default=0, help="cook's horizon in steps (0: the task's own, 220); a "
                    "longer one asks whether the chain completes when time is not the limit (diagnosis only)")
    ap.add_argument("--open-proprio", action="store_true", help="intervention: after the first subtask the policy "
                    "sees the fingers' joint angles of the reset (open) instead of their own")
    ap.add_argument("--open-steps", type=int, default=0, help="intervention: the gripper is commanded open for "
                    "the first N steps of every subtask after the first (does a closed gripper keep the pick from starting?)")
    ap.add_argument("--trace", action="store_true", help="print each cook trial's trace (when subtasks were done; "
                    "after the first, the closest approach to the next subtask's object, what the gripper held)")
    a = ap.parse_args()

    import torch

    from pipeline.policy.envs import ENVS, task_horizon
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner, rollout
    from pipeline.policy.train import torch_threads
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages.evaluate import goal_env
    from schemas.artefact import Artefact
    from sim.seeds import split_of
    from sim.tasks import COOK_SUBTASKS
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false"])
    st = open_store(a.store)
    nodes = ["pretrain", "goal", "goal_vote.hand", "finetune.hand", "evaluate.hand"]
    plan = status(st, cfg, nodes)
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    from pipeline.config import build
    from pipeline.stages.evaluate import EvaluateParams
    ep = build(EvaluateParams, {k: v for k, v in cfg.stage_params("evaluate").items()
                                if k in EvaluateParams.__dataclass_fields__}, "stages.evaluate")
    if a.newest_gripper:
        import dataclasses
        ep = dataclasses.replace(ep, ensemble_gripper=False)
    if split_of(int(ep.seed), "eval") != "dev":
        raise SystemExit(f"--config evaluates on seed {ep.seed}, not a dev seed: this diagnostic runs on dev seeds only")
    cooks = []
    for lid, oc in plan.out["evaluate.hand"].items():
        if oc.output and get(oc.output).meta["task"] == "cook":
            cooks.append(lid)
    cooks = sorted(cooks)[: a.demos or None]
    print(f"# config {a.config}  base {plan.out['pretrain'][DATASET].output[:12]}  cook demos {len(cooks)}  "
          f"trial seeds {ep.seed}..{ep.seed + a.trials - 1}")
    summary: dict = {}

    def run_cell(label, adapter, goal, task, mode, horizon):
        model, norm = load_policy(base, adapter)
        torch.manual_seed(ep.seed)
        runner = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first, ep.ensemble_gripper)
        env = OracleCue(goal_env(ENVS.get(ep.env)(ep.image_size, model.cfg.cameras), base, goal), mode)
        env.open_steps, env.open_proprio = a.open_steps, a.open_proprio
        done = np.zeros(len(COOK_SUBTASKS) if task == "cook" else 1, int)
        prog = []
        for i in range(a.trials):
            r = rollout(env, runner, task, ep.seed + i, horizon)
            subs = r.subtasks or {task: r.success}
            done += np.array([int(bool(v)) for v in subs.values()])
            prog.append(r.progress)
            if a.trace and task == "cook":
                tr = {k: ({**v, "held": sorted(v["held"])} if isinstance(v, dict) else v) for k, v in env.trace.items()}
                print(json.dumps({"trial": ep.seed + i, "mode": mode, "cell": label, **tr}), flush=True)
        env.close() if hasattr(env, "close") else None
        row = {"cell": label, "task": task, "mode": mode, "trials": a.trials, "done": done.tolist(),
               "mean_progress": round(float(np.mean(prog)), 3)}
        print(json.dumps(row), flush=True)
        summary.setdefault(f"{label}/{task}/{mode}", []).append(row)

    with torch_threads(1):
        for lid in cooks:
            goal = get(plan.out["goal_vote.hand"][lid].output)
            ad = get(plan.out["finetune.hand"][lid].output)
            for pol in a.policies:
                adapter = ad if pol == "hand" else None
                g = goal if pol == "hand" else get(plan.out["goal"][lid].output)
                for mode in a.modes:
                    run_cell(f"{pol}:{lid[:8]}", adapter, g, "cook", mode, a.horizon or task_horizon(ep.env, "cook"))
                if a.standalone:
                    for sub in COOK_SUBTASKS[1:]:
                        for mode in [m for m in a.modes if m != "stored"]:
                            run_cell(f"{pol}:{lid[:8]}", adapter, g, sub, mode, task_horizon(ep.env, sub))
            if "base" in a.policies:
                a.policies = [p for p in a.policies if p != "base"]  # the base is the same for every demo
    agg = {}
    for key, rows in summary.items():
        pol, task, mode = key.split("/")[0].split(":")[0], key.split("/")[1], key.split("/")[2]
        k = f"{pol}/{task}/{mode}"
        c = agg.setdefault(k, {"trials": 0, "done": None})
        for r in rows:
            c["trials"] += r["trials"]
            c["done"] = r["done"] if c["done"] is None else [x + y for x, y in zip(c["done"], r["done"])]
    print(json.dumps({"summary": agg, "subtasks": list(COOK_SUBTASKS)}))


if __name__ == "__main__":
    main()
