"""`hand deploy replay LOG --policy FILE --out FILE`: an exported policy (`hand export onnx`) on a recorded log.

The runtime (pipeline/deploy/, no torch) is fed the log's frames and joints, frame by frame, and
the actions it would have sent are written as a ROS 2 MCAP topic ``/policy/action`` beside the
log's recorded ``/action`` (the action in force at each frame), both at the frame times, so that
Foxglove or Rerun shows the two together before a real arm moves. docs/deploy.md has the API.
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

from pipeline.errors import ConfigError


def add(sub) -> None:
    p = sub.add_parser("deploy", help="run an exported ONNX policy with the torch-free runtime",
                       description="Run a policy file written by `hand export onnx` with the runtime a robot runs "
                       "(pipeline/deploy/: onnxruntime, numpy, opencv; docs/deploy.md).")
    s = p.add_subparsers(dest="deploy_command", metavar="SUBCOMMAND", required=True)
    r = s.add_parser("replay", help="the policy's actions on a recorded log, beside the recorded ones (MCAP)",
                     description="Feed a recorded log's frames and joints (read as ingest reads a play log) to the "
                     "runtime, reset on its first frame, and write the actions it returns as ROS 2 MCAP topic "
                     "/policy/action beside the recorded /action, both at the log's frame times.")
    r.add_argument("log", metavar="LOG", help="a recorded log (MCAP, ROS 1 bag or ROS 2 bag folder) with the "
                   "policy's camera images, /joint_states and /action")
    r.add_argument("--policy", required=True, metavar="FILE", help="the .onnx file `hand export onnx` wrote")
    r.add_argument("--out", required=True, metavar="FILE", help="the .mcap file to write (replaced if present)")
    r.add_argument("--size", type=int, metavar="PX", help="square size the views are read at (default: the file's "
                   "hand.camera_px, the evaluation's render size)")
    r.add_argument("--threads", type=int, default=1, help="onnxruntime intra-op threads (default 1)")
    r.set_defaults(func=main_replay)


def main_replay(args) -> int:
    import numpy as np

    from pipeline.cli.output import job_bar
    from pipeline.deploy import Policy
    from pipeline.deploy.replay import POLICY_TOPIC, read_log, replay
    from pipeline.logs.write import write_vector_topics

    log, out = Path(args.log), Path(args.out)
    if not log.exists():
        raise ConfigError(f"log {log} not found. Fix: pass the path of a recorded .mcap, .bag or ROS 2 bag folder")
    if out.suffix != ".mcap":
        raise ConfigError(f"--out must name an .mcap file, got {out}")
    if args.threads < 1:
        raise ConfigError(f"--threads must be >= 1, got {args.threads}")
    policy = Policy.load(args.policy, threads=args.threads)
    ep = read_log(log, policy, args.size)
    actions = replay(policy, ep, job_bar(f"replay {log.name}", "frame"))  # (T, A)
    recorded = np.asarray(ep.arrays["action"], np.float64)  # (T, A') held at the frame times
    meta = {"policy": str(args.policy), "log": str(log), "task": json.dumps(policy.meta.task),
            "topic": POLICY_TOPIC, "cameras": json.dumps(list(policy.cameras))}
    write_vector_topics(out, ep.arrays["t_ns"], {"/action": recorded, POLICY_TOPIC: actions}, {"hand_deploy": meta})
    print(f"{out}: {POLICY_TOPIC} ({len(actions)} actions of {actions.shape[1]}) beside /action "
          f"({recorded.shape[1]} wide), at {len(actions)} frame times of {log.name}")
    if recorded.shape == actions.shape:
        d = np.abs(actions - recorded).mean(0)
        print("mean |policy - recorded| per dimension: " + " ".join(f"{x:.3f}" for x in d), file=sys.stderr)
    return 0
