"""Does a base that never sees its own finger angles go on from a push to a pick? (issue 11; dev seeds)

`experiments/oracle_cook.py` found that after `slide_pot` the policy keeps the gripper shut because it
reads its own finger angles (proprio ``joint_pos_rad``, the last two entries): shown the reset's
angles instead, it opens and grasps the carrot. This diagnostic pretrains a base on the same play
data and settings with both finger angles held at one constant (their play median) in every
frame, so the policy can know its gripper only from the frames, and evaluates it, alone and with
the same constant at evaluation, under the perfect sequencer of `experiments/oracle_cook.py` (cue
``piece``), beside the stored base:

- chained ``cook`` (the task's 220 steps): subtasks done;
- ``put_object_in_pot`` and ``slide_pot`` on their own (60 steps).

    MUJOCO_GL=egl .venv/bin/python experiments/diag_finger_proprio.py \
        --store .hand/store --config configs/dev_benchmark.toml --base finger_const_base.bin --trials 10

(run from the root of the clone that ran `make benchmark`, so ``--store`` is its store)

``--base`` caches the pretrained base (an ``Artefact`` file); ``--steps`` shortens pretraining for a
smoke run. Output of the run in docs/findings/policy.md: experiments/diag_finger_proprio.out.
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import numpy as np  # noqa: E402

from oracle_cook import FINGERS, OracleCue, with_fingers  # noqa: E402


class ConstFingers:
    """Wraps an env: the fingers' joint angles read as ``value`` (2,) in every observation."""

    def __init__(self, env, value):
        self.env, self.value = env, np.asarray(value, np.float32)

    def reset(self, *a, **kw):
        return with_fingers(self.env.reset(*a, **kw), self.value)

    def step(self, action):
        return with_fingers(self.env.step(action), self.value)

    def __getattr__(self, name):
        return getattr(self.env, name)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store", help="the store `make benchmark` built")
    ap.add_argument("--config", default="configs/dev_benchmark.toml")
    ap.add_argument("--base", required=True, help="cache file of the constant-finger base")
    ap.add_argument("--steps", type=int, default=0, help="pretraining steps (0: the config's)")
    ap.add_argument("--trials", type=int, default=10)
    a = ap.parse_args()

    import torch

    from pipeline.config import build
    from pipeline.policy.envs import ENVS, task_horizon
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner, rollout
    from pipeline.policy.train import torch_threads
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages import pretrain
    from pipeline.stages.evaluate import EvaluateParams, goal_env
    from schemas.artefact import Artefact
    from sim.seeds import split_of
    from stores import open_store

    cfg, st = load_project(a.config, ["run.viz=false"]), open_store(a.store)
    plan = status(st, cfg, ["ingest", "goal", "pretrain", "evaluate.hand"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    ep = build(EvaluateParams, {k: v for k, v in cfg.stage_params("evaluate").items()
                                if k in EvaluateParams.__dataclass_fields__}, "stages.evaluate")
    if split_of(int(ep.seed), "eval") != "dev":
        raise SystemExit(f"--config evaluates on seed {ep.seed}, not a dev seed: this diagnostic runs on dev seeds only")
    play = [lg.log_id for lg in plan.logs["play"]]
    eps = {lid: get(plan.out["ingest"][lid].output) for lid in play}
    fingers = np.median(np.concatenate([np.asarray(e.arrays["joint_pos_rad"])[:, FINGERS] for e in eps.values()]), 0)
    print(f"# finger angles held at {fingers.round(4).tolist()} (their play median) in {len(eps)} play logs", flush=True)
    path = Path(a.base)
    if path.exists():
        base = Artefact.from_bytes(path.read_bytes())
    else:
        const = {}
        for lid, e in eps.items():
            q = np.array(e.arrays["joint_pos_rad"], np.float32)
            q[:, FINGERS] = fingers
            const[lid] = Artefact(e.schema, e.version, {**e.arrays, "joint_pos_rad": q}, e.meta)
        pp = build(pretrain.PretrainParams, {**cfg.stage_params("pretrain"), **({"steps": a.steps} if a.steps else {})},
                   "stages.pretrain")
        t0 = time.perf_counter()
        base = pretrain.run(pp, {"episodes": const, "goals": {lid: get(plan.out["goal"][lid].output) for lid in play}})
        print(f"# pretrained the constant-finger base ({pp.steps} steps) in {time.perf_counter() - t0:.0f} s", flush=True)
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_suffix(".tmp")
        tmp.write_bytes(base.to_bytes())
        tmp.replace(path)
    stored = get(plan.out["pretrain"][DATASET].output)
    cook = next(lid for lid, oc in sorted(plan.out["evaluate.hand"].items())
                if oc.output and get(oc.output).meta["task"] == "cook")
    goal = get(plan.out["goal"][cook].output)  # the base's own cue: the demo's tip colour and point
    with torch_threads(1):
        for name, b, const in (("stored base", stored, False), ("constant-finger base", base, True)):
            model, norm = load_policy(b, None)
            for task in ("cook", "slide_pot", "put_object_in_pot"):
                torch.manual_seed(ep.seed)
                runner = ChunkRunner(model, norm, ep.execution, ep.ensemble_m, ep.ensemble_newest_first,
                                     ep.ensemble_gripper)
                inner = ENVS.get(ep.env)(ep.image_size, model.cfg.cameras)
                env = OracleCue(goal_env(ConstFingers(inner, fingers) if const else inner, b, goal), "piece")
                done = np.zeros(4 if task == "cook" else 1, int)
                for i in range(a.trials):
                    r = rollout(env, runner, task, ep.seed + i, task_horizon(ep.env, task))
                    subs = r.subtasks or {task: r.success}
                    done += np.array([int(bool(v)) for v in subs.values()])
                print(json.dumps({"base": name, "task": task, "trials": a.trials, "done": done.tolist()}), flush=True)


if __name__ == "__main__":
    main()
