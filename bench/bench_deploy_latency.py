"""The deployed policy's control step: ``pipeline.deploy.Policy.act`` against the torch step evaluation runs.

    .venv/bin/python bench/bench_deploy_latency.py [--steps 2000] [--smoke] [--json]

Both at batch 1 on one core (onnxruntime intra/inter-op threads 1, torch threads 1), on the same
observations: two 128 px views with coloured blocks (the sim's render size), 8 joint angles and
velocities, the goal cue. The policy has the demo's shape: the pretrain stage's defaults, 4-wide
actions, a rank-8 LoRA adapter (latency does not depend on the weights, which are random). One step is the whole
``act()``: resize to 64 px, the proprio vector, the network, the temporal ensembling. Torch runs
``ChunkRunner`` with the adapter unmerged, as the evaluate stage does. The two are timed
alternately, step by step, so that a busy machine slows both alike, in wall time and in the
stepping thread's CPU time (both run their ops on the calling thread at one thread): on a shared,
oversubscribed machine the wall time measures the queue for a core, the CPU time what the step
costs a core of its own. Goals (issue 28): p50 <= 10 ms, p99 <= 20 ms, and no slower than torch.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

GOAL_P50_MS, GOAL_P99_MS = 10.0, 20.0
JOINTS, ACTION_DIM = 8, 4  # the sim kitchen's /joint_states and /action widths, as make demo's adapters have them


def policies(tmp: Path, tiny: bool = False):
    import numpy as np
    import torch

    from pipeline.export.onnx import export_onnx
    from pipeline.policy.data import Normaliser
    from pipeline.policy.lora import LoRAConv, LoRALinear, add_lora
    from pipeline.policy.merge import merge_lora
    from pipeline.policy.model import ChunkPolicy
    from pipeline.stages.finetune import FinetuneParams
    from pipeline.stages.pretrain import PretrainParams

    pp, fp = PretrainParams(), FinetuneParams()
    cfg = pp.policy_config(2 * JOINTS + 2, ACTION_DIM)  # joint angles + velocities + target_px
    if tiny:  # --smoke: the same code path at toy size
        cfg = dataclasses.replace(cfg, image_size=16, d_model=32, ff_dim=64, n_heads=2, conv_channels=(8, 16),
                                  keypoints=4)
    torch.manual_seed(0)
    model = add_lora(ChunkPolicy(cfg), fp.rank, fp.alpha, encoder=fp.encoder_lora).eval()
    with torch.no_grad():
        for m in model.modules():
            if isinstance(m, (LoRALinear, LoRAConv)):
                m.lora_b.normal_(0, 0.05)  # as after fine-tuning: the adapters change the outputs
    rng = np.random.default_rng(0)
    j = 2 * JOINTS + 2
    norm = Normaliser({"proprio_mean": rng.normal(size=j).tolist(), "proprio_std": (1 + rng.random(j)).tolist(),
                       "action_mean": rng.normal(size=ACTION_DIM).tolist(),
                       "action_std": (1 + rng.random(ACTION_DIM)).tolist()})
    meta = {"camera_px": 128, "goal": {"kind": "touch_colour", "camera": "external", "colour_bin": 12,
                                       "anchor": [0.4, 0.5]}}
    path = export_onnx(merge_lora(model), norm, tmp / "policy.onnx", meta)
    return model, norm, path


def observations(n: int):
    import numpy as np

    rng = np.random.default_rng(1)
    out = []
    for _ in range(n):
        f = np.full((128, 128, 3), 90, np.uint8)
        for colour in ((40, 200, 60), (220, 40, 40), (250, 250, 250)):
            x, y = rng.integers(10, 110, 2)
            f[y:y + 10, x:x + 10] = colour
        out.append({"frames": {"external": f, "over_shoulder": f[::-1].copy()},
                    "joint_pos_rad": rng.normal(size=JOINTS).astype(np.float32),
                    "joint_vel_rad_s": rng.normal(size=JOINTS).astype(np.float32)})
    return out


def pct(ms, q) -> float:
    import numpy as np

    return round(float(np.percentile(ms, q)), 3)


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=2000, help="timed control steps of each (default 2000)")
    ap.add_argument("--warmup", type=int, default=50)
    ap.add_argument("--smoke", action="store_true", help="a few seconds: a toy-size policy, 40 steps, 5 warm-up")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    steps, warm = (40, 5) if a.smoke else (a.steps, a.warmup)

    import numpy as np
    import onnxruntime
    import torch

    from pipeline.deploy import Policy
    from pipeline.policy.goal import GOAL_KEY
    from pipeline.policy.rollout import ChunkRunner

    torch.set_num_threads(1)
    torch.set_num_interop_threads(1)
    with tempfile.TemporaryDirectory() as d:
        model, norm, path = policies(Path(d), tiny=a.smoke)
        rt = Policy.load(path, threads=1)
    runner = ChunkRunner(model, norm)
    obs = observations(64)
    rt.reset(obs[0]["frames"])
    runner.reset()
    t_rt, t_torch, c_rt, c_torch, diff = [], [], [], [], []
    clock, cpu = time.perf_counter_ns, time.thread_time_ns  # wall; this thread's CPU (both run on the caller)
    for i in range(warm + steps):
        o = obs[i % len(obs)]
        s, cs = clock(), cpu()
        a_rt = rt.act(o["frames"], o["joint_pos_rad"], o["joint_vel_rad_s"])
        e, ce = clock(), cpu()
        a_t = runner({**o, GOAL_KEY: rt.target})
        e2, ce2 = clock(), cpu()
        if i >= warm:
            t_rt.append((e - s) / 1e6)
            t_torch.append((e2 - e) / 1e6)
            c_rt.append((ce - cs) / 1e6)
            c_torch.append((ce2 - ce) / 1e6)
            diff.append(float(np.abs(a_rt - a_t).max()))
    r = {"steps": steps, "onnxruntime": onnxruntime.__version__, "torch": torch.__version__,
         "runtime_ms": {"p50": pct(t_rt, 50), "p99": pct(t_rt, 99), "mean": round(float(np.mean(t_rt)), 3)},
         "torch_ms": {"p50": pct(t_torch, 50), "p99": pct(t_torch, 99), "mean": round(float(np.mean(t_torch)), 3)},
         "runtime_cpu_ms": {"p50": pct(c_rt, 50), "p99": pct(c_rt, 99), "mean": round(float(np.mean(c_rt)), 3)},
         "torch_cpu_ms": {"p50": pct(c_torch, 50), "p99": pct(c_torch, 99), "mean": round(float(np.mean(c_torch)), 3)},
         "load_average_1min": round(os.getloadavg()[0], 1), "cores": os.cpu_count(),
         "max_action_diff": float(max(diff))}
    r["ratio_p50"] = round(r["torch_ms"]["p50"] / r["runtime_ms"]["p50"], 2)
    r["ratio_p99"] = round(r["torch_ms"]["p99"] / r["runtime_ms"]["p99"], 2)
    r["cpu_ratio_p50"] = round(r["torch_cpu_ms"]["p50"] / r["runtime_cpu_ms"]["p50"], 2)
    met = lambda k, ratio: bool(r[k]["p50"] <= GOAL_P50_MS and r[k]["p99"] <= GOAL_P99_MS and r[ratio] >= 1.0)  # noqa: E731
    r["goals_met"], r["goals_met_cpu"] = met("runtime_ms", "ratio_p50"), met("runtime_cpu_ms", "cpu_ratio_p50")
    if a.json:
        print(json.dumps(r, indent=2))
        return 0
    print(f"act() at batch 1, one core, {steps} steps each (interleaved), "
          f"{'a toy-size policy (--smoke)' if a.smoke else 'the demo policy shape'}")
    print("  wall: what a step took on this machine as loaded; CPU: the step's own thread CPU time, what one core")
    print("  to itself would take")
    print(f"  {'':<32}{'wall p50':>9}{'p99':>8}{'mean':>8}{'CPU p50':>9}{'p99':>8}{'mean':>8}  ms")
    for name, k in (("runtime (onnxruntime " + r["onnxruntime"] + ")", "runtime"),
                    ("torch ChunkRunner (" + r["torch"] + ")", "torch")):
        w, c = r[k + "_ms"], r[k + "_cpu_ms"]
        print(f"  {name:<32}{w['p50']:>9.2f}{w['p99']:>8.2f}{w['mean']:>8.2f}{c['p50']:>9.2f}{c['p99']:>8.2f}{c['mean']:>8.2f}")
    print(f"  torch / runtime: wall {r['ratio_p50']}x at p50, {r['ratio_p99']}x at p99; CPU {r['cpu_ratio_p50']}x at p50; "
          f"max |action diff| {r['max_action_diff']:.2e}")
    verdict = lambda ok: "met" if ok else "NOT met"  # noqa: E731
    print(f"  goals p50 <= {GOAL_P50_MS} ms, p99 <= {GOAL_P99_MS} ms, no slower than torch: "
          + ("judged at full size only (not --smoke)" if a.smoke else
             f"wall {verdict(r['goals_met'])}, CPU {verdict(r['goals_met_cpu'])}"))
    print(f"  load average over the last minute: {r['load_average_1min']} on {r['cores']} cores")
    return 0


if __name__ == "__main__":
    sys.exit(main())
