"""`hand export lerobot|onnx DEMO`: what one hand demo produces, in formats other tools read.

- ``lerobot``: the demo's retrieved play windows as a LeRobot v3.0 dataset (pipeline/export/lerobot.py).
- ``onnx``: the demo's fine-tuned policy, LoRA merged into the base and normalisation folded in,
  as one ONNX file (pipeline/export/onnx.py documents its inputs and outputs).

Both run the demo's stages first, like `hand adapt` (play stages come from the store when up to date).
"""
from __future__ import annotations

import sys

from pipeline.cli.adapt import for_one_demo, targets_for
from pipeline.cli.common import add_dataset_flags
from pipeline.errors import ConfigError, HandError


def add(sub) -> None:
    p = sub.add_parser("export", help="export a demo's retrieved data (LeRobot) or its policy (ONNX)",
                       description="Run the stages for one hand demo, then write what it produced in a format "
                       "other tools read: `export lerobot` (dataset) or `export onnx` (deployable policy).")
    fmt = p.add_subparsers(dest="format", metavar="FORMAT", required=True)
    for name, helptext, out_help in (
        ("lerobot", "the retrieved play windows as a LeRobot v3.0 dataset folder",
         "the dataset folder to create (must be new or empty)"),
        ("onnx", "the fine-tuned policy, LoRA merged, as one ONNX file (inputs/outputs in its metadata)",
         "the .onnx file to write"),
    ):
        q = fmt.add_parser(name, help=helptext, description=helptext[0].upper() + helptext[1:] + ".")
        q.add_argument("demo", metavar="DEMO", help="the hand demo: MCAP, ROS bag, or video (.mp4 .mov .webm .mkv)")
        q.add_argument("--method", default="hand", help="policy method whose retrieval/adapter to export (default: hand)")
        q.add_argument("--out", required=True, metavar="DIR" if name == "lerobot" else "FILE", help=out_help)
        q.add_argument("--task", help="the demonstrated task, overriding the log's metadata")
        q.add_argument("--subtasks", type=int, metavar="N", help="number of subtasks, overriding the log's metadata")
        add_dataset_flags(q)
        q.set_defaults(func=main_lerobot if name == "lerobot" else main_onnx)


def _run_for_demo(args, target: str, with_goal: bool = False):
    """Bring ``target`` (``with_goal``: the method's fine-tune and its goal vote, ``targets_for``) up to
    date for this demo only. -> (plan, store, demo log id)."""
    from pipeline.runner import failed, run

    demo, cfg, st = for_one_demo(args)
    targets = targets_for(cfg, args.method)[1] if with_goal else [target]
    plan = run(st, cfg, targets, echo=lambda m: print(m, file=sys.stderr))
    ids = [lg.log_id for lg in plan.logs.get("demo", [])]
    if not ids:
        raise HandError(f"{demo} was not recognised as a log")
    oc = plan.out.get(target, {}).get(ids[0])
    if failed(plan) or oc is None or oc.output is None:
        raise HandError(f"the stages for {demo.name} failed; see `hand status {target}`")
    return plan, st, ids[0]


def _load(st, oid: str):
    from schemas.artefact import Artefact

    return Artefact.from_bytes(st.get(oid), oid[:12])


def main_lerobot(args) -> int:
    from dags.graph import POLICY_METHODS
    from pipeline.export.lerobot import Window, write_lerobot

    node = POLICY_METHODS.get(args.method, (None,))[0]
    if node is None:
        raise ConfigError(f"--method {args.method} retrieves nothing; use one of "
                          f"{sorted(m for m, (r, _) in POLICY_METHODS.items() if r)}")
    plan, st, demo_id = _run_for_demo(args, node)
    ret = _load(st, plan.out[node][demo_id].output).require("retrieved")
    task = args.task or ret.meta.get("task")
    if not task:
        raise ConfigError(f"{args.demo} names no task. Fix: pass --task NAME (or a NAME.json sidecar for a video)")
    play = plan.out.get("ingest", {})
    episodes: dict[str, object] = {}
    windows = []
    a = ret.arrays
    for j in range(len(a["log_index"])):
        lid = ret.meta["log_ids"][int(a["log_index"][j])]
        if lid not in episodes:
            if lid not in play or play[lid].output is None:
                raise HandError(f"play log {lid[:12]} has no ingested episode; run `hand run ingest` first")
            episodes[lid] = _load(st, play[lid].output)
        windows.append(Window(episodes[lid], int(a["window"][j, 0]), int(a["window"][j, 1]), float(a["weight"][j]),
                              float(a["cost"][j]), int(a["query"][j])))
    info = write_lerobot(args.out, windows, task)
    print(f"LeRobot v3.0 dataset: {args.out}  ({info['total_episodes']} episodes from {len(episodes)} play logs, "
          f"{info['total_frames']} frames at {info['fps']} fps, task {task!r}, cameras "
          f"{[k for k, v in info['features'].items() if v['dtype'] == 'video']})")
    return 0


def main_onnx(args) -> int:
    import numpy as np

    from pipeline.config import build
    from pipeline.export.onnx import export_onnx, io_doc, runtime_meta
    from pipeline.stages.evaluate import EvaluateParams
    from pipeline.policy.io import load_policy
    from pipeline.policy.merge import merge_lora
    from dags.graph import vote_node
    from pipeline.runner import DATASET

    target = f"finetune.{args.method}"
    vote = vote_node(args.method)  # the colour its evaluation looks for
    plan, st, demo_id = _run_for_demo(args, target, with_goal=True)
    adapter = _load(st, plan.out[target][demo_id].output)
    base = _load(st, plan.out["pretrain"][DATASET].output)
    model, norm = load_policy(base, adapter)
    merged = merge_lora(model)
    meta = {"task": args.task or adapter.meta.get("task"), "method": args.method, "demo_log_id": demo_id,
            "adapter": plan.out[target][demo_id].output, "kind": adapter.meta.get("kind")}
    goal = plan.out.get(vote, {}).get(demo_id)
    ev = build(EvaluateParams, plan.cfg.stage_params("evaluate"), "stages.evaluate")  # how evaluation ran it
    # what a deployment locates for target_px, and how it blends chunks: as the evaluation did
    meta.update(runtime_meta(base.meta, _load(st, goal.output).meta if goal is not None and goal.output else None, ev))
    path = export_onnx(merged, norm, args.out, meta)
    print(f"ONNX policy: {path}  ({path.stat().st_size / 1e6:.1f} MB, {meta['kind']} merged into the base)")
    for side, spec in io_doc(merged.cfg).items():
        for name, d in spec.items():
            print(f"  {side[:-1]:<6} {name:<8} {str(d['shape']):<22} {d['dtype']:<8} {d['units']}")
    try:
        import onnxruntime as ort
        import torch
    except ImportError:
        return 0
    cfg = merged.cfg
    rng = np.random.default_rng(0)
    frames = rng.integers(0, 256, (1, len(cfg.cameras), cfg.image_size, cfg.image_size, 3), dtype=np.uint8)
    proprio = norm.pm[None].astype(np.float32)
    got = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"]).run(
        ["action"], {"frames": frames, "proprio": proprio})[0]
    with torch.no_grad():
        want = norm.unaction(model(torch.from_numpy(frames), torch.from_numpy(norm.proprio(proprio))).numpy())
    print(f"check: onnxruntime vs the unmerged torch policy on one observation: max |diff| = "
          f"{float(np.abs(got - want).max()):.2e}")
    return 0
