"""What the adapter can carry in the affordances world: fine-tune arms on each grouped task's demo,
all evaluated with HAND's own voted goal cue (goal_vote.hand) on the same trial seeds, so only the
adapter differs (each arm builds its own training windows, whatever the config's [stages.trainset]
says). Each rollout is also scored by the group's other detectors (the demo swap).

    .venv/bin/python experiments/affordances_adapter.py [--config configs/affordances.toml] \
        [--store .hand/store] [--tasks push_green_block_left ...] [--arms base_vote hand oracle ...] [--trials 10]

Arms (ARMS below): ``base_vote`` is the base alone with the cue; ``hand`` is the fine-tune on
HAND's matched windows (retrieve.hand, the finetune stage's params; ``hand_whole``: each window
stretched to its play sub-trajectory, ``_top10``: the 10 best-weighted only, through the trainset
stage's ``span`` / ``top``, which is what configs/affordances.toml now trains on); ``oracle*`` fine-tune on the ground-truth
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

# arm -> (retrieval node or None for no adapter, [stages.trainset] overrides, finetune param overrides,
# train every transformer weight)
ARMS = {
    "base_vote": (None, {}, {}, False),
    "hand": ("retrieve.hand", {}, {}, False),
    "hand_500": ("retrieve.hand", {}, {"steps": 500}, False),
    "oracle": ("retrieve.oracle", {}, {}, False),
    "oracle_500": ("retrieve.oracle", {}, {"steps": 500}, False),
    "oracle_r32_500": ("retrieve.oracle", {}, {"steps": 500, "rank": 32, "alpha": 32.0}, False),
    "oracle_full_500": ("retrieve.oracle", {}, {"steps": 500, "lr": 1e-3}, True),
    "oracle_enc_300": ("retrieve.oracle", {}, {"steps": 300, "encoder_lora": True}, False),
    # HAND's windows stretched to the whole play sub-trajectory each falls in (the play log's own
    # segmentation, no ground truth): an S-DTW match covers the part of the behaviour the hand's
    # sub-trajectory shows, often ending before the push or the lift is done
    "hand_whole": ("retrieve.hand", {"span": "segment"}, {}, False),
    "hand_whole_top10": ("retrieve.hand", {"span": "segment", "top": 10}, {}, False),  # and the 10 best-weighted only
}
TARGETS = ["pretrain", "tokens", "goal_vote.hand", "goal", "segment"]  # what every arm reads, beside its retrieval


class Arms:
    """Trains an arm's adapter for one demo from a store that ran the config's plan (``plan``): its
    retrieval's windows through the trainset stage (the arm's overrides), then the finetune stage or,
    for a full arm, every transformer weight."""

    def __init__(self, cfg, plan, get):
        from pipeline.config import build
        from pipeline.runner import DATASET
        from pipeline.stages import finetune

        self.plan, self.get = plan, get
        self.base = get(plan.out["pretrain"][DATASET].output)
        self.play = [lg.log_id for lg in plan.logs["play"]]
        self.tokens = {lid: get(plan.out["tokens"][lid].output) for lid in self.play}
        self.frames: dict = {}  # the play frames and goals, loaded only for an arm that trains the encoders
        self.ft = build(finetune.FinetuneParams, cfg.stage_params("finetune"), "stages.finetune")

    def adapter(self, arm: str, demo_log: str):
        """-> the arm's fine-tuned policy artefact for ``demo_log``, or None for an arm without one."""
        from pipeline.stages import finetune, trainset

        retrieval, t_over, f_over, full = ARMS[arm]
        if not retrieval:
            return None
        ret = self.get(self.plan.out[retrieval][demo_log].output)
        segs = {lid: self.get(self.plan.out["segment"][lid].output) for lid in ret.meta["log_ids"]} \
            if t_over.get("span") == "segment" else {}
        windows = trainset.run(trainset.TrainsetParams(**t_over), {"retrieved": ret, "segments": segs})
        fp = finetune.FinetuneParams(**{**vars(self.ft), **f_over})
        tr = {"base": self.base, "retrieved": windows}
        if fp.encoder_lora:
            if not self.frames:
                self.frames.update(episodes={lid: self.get(self.plan.out["ingest"][lid].output) for lid in self.play},
                                   goals={lid: self.get(self.plan.out["goal"][lid].output) for lid in self.play})
            tr.update(self.frames)
        else:
            tr["tokens"] = self.tokens
        return full_transformer(fp, tr) if full else finetune.run(fp, tr)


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
    from pipeline.runner import run
    from pipeline.stages import evaluate
    from pipeline.stages.report_policy import wilson
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(args.config, ["run.viz=false"])
    st = open_store(args.store)
    targets = sorted({ARMS[a][0] for a in args.arms if ARMS[a][0]}) + TARGETS
    print(f"running (cached) {targets} ...", flush=True)
    plan = run(st, cfg, targets, echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    arms = Arms(cfg, plan, get)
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
            adapter = arms.adapter(arm, lg.log_id)
            ins = {"base": arms.base, "demo": demo, "goal": goal, **({"adapter": adapter} if adapter else {})}
            ep = build(evaluate.EvaluateParams, {**ev_cfg, **({} if adapter else {"policy": "base"})}, "stages.evaluate")
            out = evaluate.run(ep, ins)
            k, n = int(out.arrays["success"].sum()), len(out.arrays["success"])
            sib = {r: int(v) for r, v in out.meta.get("rivals", {}).items()}
            rows.setdefault(task, {})[arm] = {"success": k, "trials": n, "ci95": wilson(k, n), "sibling": sib}
            print(f"{task:24s} {arm:16s} {k:2d}/{n}  Wilson 95% {wilson(k, n)}  did the sibling: {sib}", flush=True)
    print(json.dumps(rows, sort_keys=True))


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
