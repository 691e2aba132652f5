"""What the adapter can carry in the affordances world: fine-tune arms on each grouped task's demo,
all evaluated with HAND's own voted goal cue (goal_vote.hand) on the same trial seeds, so only the
adapter differs (each arm builds its own training windows, whatever the config's [stages.trainset]
says). Each rollout is also scored by the group's other detectors (the demo swap).

    .venv/bin/python experiments/affordances_adapter.py [--config configs/affordances.toml] \
        [--store .hand/store] [--tasks push_green_block_left ...] [--arms base_vote hand oracle ...] [--trials 10]

Arms (ARMS below): ``base_vote`` is the base alone with the cue; ``hand`` is the fine-tune on
HAND's matched windows (retrieve.hand, the finetune stage's params; ``hand_whole``: each window
stretched to its play sub-trajectory, ``_top10``: the 10 best-weighted only, which is what
configs/affordances.toml now trains on); ``oracle*`` fine-tune on the ground-truth
windows of the demo's task (retrieve.oracle), so a task that fails there fails for the policy, not
for retrieval; the suffixes raise the steps or the LoRA rank, or train every transformer weight
(``_full``), or adapt the encoders' keypoint path too (``_enc``). It runs (cached) what it needs
through the runner first. ``--cue-bin`` replaces the voted colour with a given one (an oracle cue), to
tell a wrong cue from an adapter that cannot carry the behaviour. Dev seeds only (the config's demo and evaluate seeds): it is for tuning.
Prints per arm and task the successes with Wilson intervals and the sibling task's count, then JSON.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

# arm -> (retrieval node or None for no adapter, finetune param overrides, train every transformer weight)
ARMS = {
    "base_vote": (None, {}, False),
    "hand": ("retrieve.hand", {}, False),
    "hand_500": ("retrieve.hand", {"steps": 500}, False),
    "oracle": ("retrieve.oracle", {}, False),
    "oracle_500": ("retrieve.oracle", {"steps": 500}, False),
    "oracle_r32_500": ("retrieve.oracle", {"steps": 500, "rank": 32, "alpha": 32.0}, False),
    "oracle_full_500": ("retrieve.oracle", {"steps": 500, "lr": 1e-3}, True),
    "oracle_enc_300": ("retrieve.oracle", {"steps": 300, "encoder_lora": True}, False),
    # HAND's windows stretched to the whole play sub-trajectory each falls in (the play log's own
    # segmentation, no ground truth): an S-DTW match covers the part of the behaviour the hand's
    # sub-trajectory shows, often ending before the push or the lift is done
    "hand_whole": ("retrieve.hand", {"whole": True}, False),
    "hand_whole_top10": ("retrieve.hand", {"whole": True, "top": 10}, False),  # and only the 10 best-weighted windows
}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--tasks", nargs="*", default=None, help="only these tasks (default: every grouped demo)")
    ap.add_argument("--arms", nargs="*", default=["base_vote", "hand", "oracle", "oracle_500"], choices=sorted(ARMS))
    ap.add_argument("--trials", type=int, default=10)
    ap.add_argument("--cue-bin", type=int, default=None,
                    help="an oracle cue: locate this colour bin (objects.colour_bins) instead of the voted one, "
                         "near the voted anchor (12 = the green block)")
    args = ap.parse_args()

    from pipeline.config import build
    from pipeline.project import load_project
    from pipeline.runner import DATASET, run
    from pipeline.stages import evaluate, finetune
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(args.config, ["run.viz=false"])
    st = open_store(args.store)
    need = {r for r, _, _ in (ARMS[a] for a in args.arms) if r}
    targets = sorted(need) + ["pretrain", "tokens", "goal_vote.hand", "goal", "segment"]
    print(f"running (cached) {targets} ...", flush=True)
    plan = run(st, cfg, targets, echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    base = get(plan.out["pretrain"][DATASET].output)
    play = [lg.log_id for lg in plan.logs["play"]]
    tokens = {lid: get(plan.out["tokens"][lid].output) for lid in play}
    frames = {}  # the play frames and goals, loaded only for an arm that trains the encoders
    ft = build(finetune.FinetuneParams, cfg.stage_params("finetune"), "stages.finetune")
    ev_cfg = {**cfg.stage_params("evaluate"), "trials": args.trials, "record_trials": 0}
    rows: dict = {}
    for lg in plan.logs["demo"]:
        demo = get(plan.out["ingest"][lg.log_id].output)
        task = demo.meta["task"]
        if args.tasks and task not in args.tasks:
            continue
        goal = get(plan.out["goal_vote.hand"][lg.log_id].output)
        if args.cue_bin is not None:
            goal = Artefact(goal.schema, goal.version, goal.arrays, {**goal.meta, "colour_bin": args.cue_bin})
        for arm in args.arms:
            retrieval, over, full = ARMS[arm]
            ins = {"base": base, "demo": demo, "goal": goal}
            if retrieval:
                over = dict(over)
                ret = get(plan.out[retrieval][lg.log_id].output)
                top = over.pop("top", 0)
                if top:
                    ret = best(ret, top)
                if over.pop("whole", False):
                    ret = whole_segments(ret, {lid: get(plan.out["segment"][lid].output) for lid in ret.meta["log_ids"]})
                fp = finetune.FinetuneParams(**{**vars(ft), **over})
                tr = {"base": base, "retrieved": ret}
                if fp.encoder_lora:
                    if not frames:
                        frames.update(episodes={lid: get(plan.out["ingest"][lid].output) for lid in play},
                                      goals={lid: get(plan.out["goal"][lid].output) for lid in play})
                    tr.update(frames)
                else:
                    tr["tokens"] = tokens
                ins["adapter"] = full_transformer(fp, tr) if full else finetune.run(fp, tr)
                ep = build(evaluate.EvaluateParams, ev_cfg, "stages.evaluate")
            else:
                ep = build(evaluate.EvaluateParams, {**ev_cfg, "policy": "base"}, "stages.evaluate")
            out = evaluate.run(ep, ins)
            k, n = int(out.arrays["success"].sum()), len(out.arrays["success"])
            sib = {r: int(v) for r, v in out.meta.get("rivals", {}).items()}
            rows.setdefault(task, {})[arm] = {"success": k, "trials": n, "ci95": wilson(k, n), "sibling": sib}
            print(f"{task:24s} {arm:16s} {k:2d}/{n}  Wilson 95% {wilson(k, n)}  did the sibling: {sib}", flush=True)
    print(json.dumps(rows, sort_keys=True))


def best(ret, n: int):
    """The ``n`` best-weighted windows of a retrieved set."""
    import numpy as np

    from schemas.artefact import Artefact

    keep = np.sort(np.argsort(-ret.arrays["weight"], kind="stable")[:n])
    per_window = {k for k, v in ret.arrays.items() if len(v) == len(ret.arrays["weight"]) and k != "query_window"}
    return Artefact(ret.schema, ret.version, {k: (v[keep] if k in per_window else v) for k, v in ret.arrays.items()},
                    ret.meta)


def whole_segments(ret, segments):
    """A retrieved set whose windows cover the whole play sub-trajectory (segment stage bounds) that
    holds each window's middle frame, with the window's own frames kept."""
    import numpy as np

    from schemas.artefact import Artefact

    win = ret.arrays["window"].astype(np.int64).reshape(-1, 2).copy()
    for j, li in enumerate(ret.arrays["log_index"].astype(int)):
        b = segments[ret.meta["log_ids"][li]].arrays["bounds"].reshape(-1, 2)
        mid = (win[j, 0] + win[j, 1]) // 2
        k = int(np.clip(np.searchsorted(b[:, 0], mid, side="right") - 1, 0, len(b) - 1))
        win[j] = [min(win[j, 0], b[k, 0]), max(win[j, 1], b[k, 1])]
    return Artefact(ret.schema, ret.version, {**ret.arrays, "window": win}, ret.meta)


def full_transformer(p, inputs):
    """Every transformer weight of the base trained (encoders frozen, observation tokens cached), not
    LoRA: whether the adapter's rank is what limits it. -> a "full" policy artefact."""
    import torch

    from pipeline.policy.data import Normaliser
    from pipeline.policy.io import load_policy, policy_artefact, state_arrays
    from pipeline.policy.train import train
    from pipeline.stages.finetune import training_set

    base, cfg, data, extra = training_set(p, inputs)
    model, _ = load_policy(base)
    torch.manual_seed(p.seed)
    for name, w in model.named_parameters():
        w.requires_grad_(not name.startswith(("encoders.", "proprio.")))
    summary = train(model, [w for w in model.parameters() if w.requires_grad], data, Normaliser(base.meta["norm"]),
                    p.train_spec(cache_obs=True), desc="finetune (transformer)")
    return policy_artefact("full", state_arrays(model.state_dict()), cfg, base.meta["norm"], summary, **extra)


if __name__ == "__main__":
    main()
