"""Does the exported file, run by the torch-free runtime alone, do the task trial for trial as the torch
policy does? (issue 28)

    .venv/bin/python experiments/deploy_parity.py --store .hand/store [--config configs/demo.toml]
        [--root .] [--trials 30] [--tasks reach_green_block press_button close_microwave]

For one HAND adapter per standard task (the hand demo of that task in ``[dataset] demo``), the
evaluate stage runs twice on the same trial seeds: ``policy = "adapter"`` (torch, as `make demo`
evaluates it) and ``policy = "onnx"`` (the adapter exported as `hand export onnx` writes it and
driven through pipeline/deploy only). It prints per task the successes of each, how many trials
agree on success and on episode length, and the largest progress difference; and, as a check
that the torch side is the stored evaluation, the stored ``evaluate.hand`` result on its own seeds.

The store is only read: the script plans over a scratch view of it (its records, refs and state
copied, its objects linked), so nothing is written there.
"""
from __future__ import annotations

import argparse
import os
import shutil
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("PYOPENGL_PLATFORM", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

TASKS = ("reach_green_block", "press_button", "close_microwave")


def store_view(store: Path, tmp: Path):
    from stores.local import LocalStore

    for d in ("records", "refs", "state"):
        if (store / d).exists():
            shutil.copytree(store / d, tmp / d)
    (tmp / "objects").symlink_to((store / "objects").resolve())
    return LocalStore(tmp)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--store", required=True, help="a store `make demo` filled (read only)")
    ap.add_argument("--config", default="configs/demo.toml")
    ap.add_argument("--root", default=".", help="the folder the config's data paths are relative to")
    ap.add_argument("--trials", type=int, default=30)
    ap.add_argument("--tasks", nargs="+", default=list(TASKS))
    a = ap.parse_args()

    import numpy as np

    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import DATASET, status
    from pipeline.stages import evaluate
    from schemas.artefact import Artefact

    cfg = load_project(a.config, root=str(Path(a.root).resolve()))
    nodes = ["pretrain", "ingest", "finetune.hand", "goal_vote.hand", "evaluate.hand"]
    with tempfile.TemporaryDirectory() as tmp:
        st = store_view(Path(a.store), Path(tmp))
        plan = status(st, cfg, nodes)
        load = lambda node, part: Artefact.from_bytes(st.get(plan.out[node][part].output))  # noqa: E731
        if plan.out["pretrain"].get(DATASET) is None or plan.out["pretrain"][DATASET].output is None:
            print(f"the store has no up-to-date pretrain output yet ({plan.out['pretrain'].get(DATASET)}): run make demo")
            return 1
        base = load("pretrain", DATASET)
        ev_params = cfg.stage_params("evaluate")
        print(f"config {a.config}, store {a.store}, {a.trials} trials per task, evaluate params {ev_params or 'defaults'}")
        print(f"{'task':<20}{'seeds':>13}{'torch':>7}{'onnx':>6}{'same success':>14}{'same steps':>12}"
              f"{'max |dprog|':>13}{'torch s':>9}{'onnx s':>8}   stored evaluate.hand (torch, make demo)")
        total = [0, 0, 0, 0]
        for task in a.tasks:
            demos = [lg for lg in plan.logs["demo"] if lg.path.stem.startswith(f"hand_{task}_")]
            if not demos:
                print(f"{task:<20} no hand demo of this task in [dataset] demo")
                continue
            did = demos[0].log_id
            if plan.out["finetune.hand"].get(did) is None or plan.out["finetune.hand"][did].output is None:
                print(f"{task:<20} finetune.hand not in the store yet for {demos[0].path.name}")
                continue
            inputs = {"base": base, "adapter": load("finetune.hand", did), "demo": load("ingest", did),
                      "goal": load("goal_vote.hand", did)}
            res, secs = {}, {}
            for kind in ("adapter", "onnx"):
                p = build(evaluate.EvaluateParams, {**ev_params, "trials": a.trials, "record_trials": 0, "policy": kind},
                          "stages.evaluate")
                t0 = time.perf_counter()
                res[kind] = evaluate.run(p, inputs).arrays
                secs[kind] = time.perf_counter() - t0
            t, o = res["adapter"], res["onnx"]
            same = int((t["success"] == o["success"]).sum())
            same_steps = int((t["steps"] == o["steps"]).sum())
            stored = plan.out["evaluate.hand"].get(did)
            note = "not in the store"
            if stored is not None and stored.output:
                s = load("evaluate.hand", did).arrays
                n = len(s["success"])
                mine = t["success"][:n] if np.array_equal(s["seed"], t["seed"][:n]) else None
                note = (f"{int(s['success'].sum())}/{n} on seeds {int(s['seed'][0])}-{int(s['seed'][-1])}, "
                        + ("per trial equal to this run's first " + str(n) if mine is not None and
                           np.array_equal(mine, s["success"]) else "DIFFERENT from this run"))
            total = [total[0] + int(t["success"].sum()), total[1] + int(o["success"].sum()), total[2] + same,
                     total[3] + len(t["success"])]
            print(f"{task:<20}{int(t['seed'][0]):>7}-{int(t['seed'][-1]):<5}{int(t['success'].sum()):>7}"
                  f"{int(o['success'].sum()):>6}{same:>9}/{len(t['success']):<4}{same_steps:>8}/{len(t['steps']):<3}"
                  f"{float(np.abs(t['progress'] - o['progress']).max()):>13.2e}{secs['adapter']:>9.0f}{secs['onnx']:>8.0f}"
                  f"   {note}", flush=True)
        print(f"all: torch {total[0]}/{total[3]}, onnx runtime {total[1]}/{total[3]}, "
              f"success equal on {total[2]}/{total[3]} trials")
    return 0


if __name__ == "__main__":
    sys.exit(main())
