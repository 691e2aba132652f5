"""`hand adapt DEMO`: from one hand demo (MCAP, bag or video) to a fine-tuned adapter, timed stage by stage.

Runs every per-demo stage (ingest, point, track, segment, paths, embed, retrieve, finetune) through
the ordinary runner with ``[dataset] demo`` set to just this file, so the pretrained base and the
play index are reused from the store when they are up to date (build them first with
`hand run pretrain index`). Prints a per-stage time breakdown and the adapter's object id and path.
"""
from __future__ import annotations

import dataclasses
import os
import sys
import time
from pathlib import Path

from pipeline.cli.common import add_dataset_flags, project, store
from pipeline.errors import ConfigError, HandError

# One fine-tune alone (`hand adapt`, `hand export`): its thread count. Cached tokens leave only the
# transformer's matrix products, which do use a second core.
ALONE_THREADS = min(2, os.cpu_count() or 1)


def add(sub) -> None:
    p = sub.add_parser("adapt", help="hand demo -> LoRA adapter, with a per-stage time breakdown",
                       description="Adapt the pretrained policy to one hand demo: ingest, point, track, segment, "
                       "paths, embed, retrieve and finetune for DEMO only (play stages come from the store).")
    p.add_argument("demo", metavar="DEMO", help="the hand-demo log: MCAP, ROS bag, or a video (.mp4 .mov .webm .mkv; "
                   "an optional NAME.json beside it gives task and n_subtasks)")
    p.add_argument("--method", default="hand", help="policy method node finetune.METHOD (default: hand)")
    p.add_argument("--out", metavar="FILE", help="also copy the adapter artefact (safetensors) to FILE")
    p.add_argument("--task", help="the demonstrated task, overriding the log's metadata (e.g. press_button)")
    p.add_argument("--subtasks", type=int, metavar="N", help="number of subtasks in the demo, overriding its metadata")
    p.add_argument("--threads", type=int, metavar="N",
                   help=f"torch CPU threads for the fine-tune (default: {ALONE_THREADS}, this machine's cores up "
                        "to 2: the fine-tune runs alone, unlike the worker pool's one-thread fine-tunes of "
                        "[stages.finetune] threads). On the 2-vCPU dev VM a press demo took 12.6 s at 2 threads "
                        "and 21.3 s at 1. The count is part of the adapter's run key: bit-identical training "
                        "needs the same count")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def demo_overrides(args) -> dict:
    """--task / --subtasks as ingest param overrides (they change only hand logs' episodes), and
    --threads (default ``ALONE_THREADS``) as the fine-tune's thread count."""
    over = {k: v for k, v in (("task", getattr(args, "task", None)), ("n_subtasks", getattr(args, "subtasks", None)))
            if v is not None}
    stages = {"ingest": over} if over else {}
    threads = getattr(args, "threads", None)
    threads = ALONE_THREADS if threads is None else threads
    if threads < 1:
        raise ConfigError(f"--threads must be >= 1, got {threads}")
    stages["finetune"] = {"threads": threads}
    return {"stages": stages}


def for_one_demo(args):
    """-> (demo path, config with ``[dataset] demo`` set to just DEMO and no probes, store); checks
    that DEMO exists and ``--method`` names a policy method. Shared by `hand adapt` and `hand export`."""
    from dags.graph import POLICY_METHODS

    demo = Path(args.demo).expanduser().absolute()
    if not demo.exists():
        raise ConfigError(f"hand demo {demo} not found. Fix: pass the path of a recorded .mcap, bag or video")
    if args.method not in POLICY_METHODS:
        raise ConfigError(f"--method must be one of {sorted(POLICY_METHODS)}, got {args.method!r}")
    cfg = project(args, demo_overrides(args))
    # one adapter: a config with [run] policy_seeds > 1 (the benchmark's) would also train seeds 1..n-1;
    # every method can be asked for, whichever [run] methods the config's runs build
    cfg = dataclasses.replace(cfg, dataset=dataclasses.replace(cfg.dataset, demo=(str(demo),), probe=()),
                              run=dataclasses.replace(cfg.run, policy_seeds=1, methods=(), bases=1))
    return demo, cfg, store(args)


def targets_for(cfg, method: str) -> tuple[str, list[str]]:
    """-> (the method's fine-tune node, the run targets): that node, plus the ``goal_vote`` node whose
    colour its policy looks for where the graph has one (a base with the goal cue)."""
    from dags.graph import nodes, vote_node
    from pipeline.runner import graph_of

    target, vote = f"finetune.{method}", vote_node(method)
    return target, [target] + ([vote] if vote in nodes(graph_of(cfg)) else [])


def main(args) -> int:
    from pipeline.runner import DATASET, failed, run

    demo, cfg, st = for_one_demo(args)
    target, targets = targets_for(cfg, args.method)
    lines: list[tuple[float, str]] = []
    t0 = time.perf_counter()
    plan = run(st, cfg, targets, echo=lambda m: lines.append((time.perf_counter(), m)))
    total = time.perf_counter() - t0
    demo_ids = [lg.log_id for lg in plan.logs.get("demo", [])]
    if not demo_ids:
        from pipeline.logs.readers import log_suffixes

        raise HandError(f"{demo} was not recognised as a log (expected a file ending in "
                        f"{', '.join(log_suffixes())}, or a bag folder)")
    print(f"{'stage':<16} {'state':<8} {'seconds':>8}")
    for node, outs in plan.out.items():
        mine = [o for part, o in outs.items() if part in demo_ids]
        shared = outs.get(DATASET)
        play = [o for part, o in outs.items() if part not in demo_ids and part != DATASET]
        for o in mine + ([shared] if shared else []):
            rec = st.get_record(o.key) if o.key else None
            secs = rec.get("seconds", 0.0) if (rec and o.state == "ran") else 0.0
            print(f"{node:<16} {o.state:<8} {secs:8.2f}" + (f"  {o.error}" if o.error else ""))
        if play:
            ran = sum(o.state == "ran" for o in play)
            print(f"{node:<16} {'play':<8} {'':>8}  {len(play)} play logs: {ran} ran, {len(play) - ran} up to date/other")
    print(f"{'total (wall)':<16} {'':<8} {total:8.2f}")
    for _, m in lines:
        if m.startswith("FAILED"):
            print(m, file=sys.stderr)
    oc = plan.out.get(target, {}).get(demo_ids[0])
    if failed(plan) or oc is None or oc.output is None:
        print(f"adapt failed; see `hand status {target}`", file=sys.stderr)
        return 1
    where = Path(getattr(st, "root", "")) / "objects" / oc.output[:2] / oc.output[2:] if hasattr(st, "root") else None
    print(f"adapter: {oc.output}" + (f"  ({where})" if where else f"  (in {st.url})"))
    _print_goal(st, plan, args.method, demo_ids[0])
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_bytes(st.get(oc.output))
        print(f"adapter copied to {args.out}")
    return 0


def _print_goal(st, plan, method: str, demo_id: str) -> None:
    """The goal colour the adapter's policy looks for (stage goal_vote, run with the fine-tune), where
    its graph has one."""
    from dags.graph import vote_node
    from schemas.artefact import Artefact

    gv = plan.out.get(vote_node(method), {}).get(demo_id)
    if gv is not None and gv.output:
        g = Artefact.from_bytes(st.get(gv.output)).meta
        where = (f", its piece nearest ({g['anchor'][0]:.3f}, {g['anchor'][1]:.3f}) of the image" if g.get("anchor")
                 else "")
        print(f"goal cue: colour bin {g['colour_bin']}{where} in the {g['camera']} view ({g.get('source')}); the "
              "policy's proprio 'target_px' is where that lies in each episode's first frame")
