"""The simulated kitchen: play-data throughput and per-primitive success rates.

    .venv/bin/python bench/bench_sim.py [--episodes 8] [--steps 150] [--jobs 2] [--seeds 50] [--json] [--smoke]

1. Throughput, 128x128, both cameras: transitions/s of ``hand sim play``'s job runner over
   ``--jobs`` processes (simulate, render, encode JPEG, write MCAP; process start-up included),
   against the goal of 200/s (a prototype reached ~217/s here), plus one process alone.
2. Rendering: ms per frame with our fast visual settings vs MuJoCo's defaults (shadows,
   4x multisampling, fine tessellation), same scene and camera.
3. Success rates: the scripted expert per primitive over ``--seeds`` seeds (``cook`` over fewer),
   the hand demos over 10 seeds per task, and the task-primitive attempts inside 16 play logs
   (with how still the pauses are and how rarely a primitive slows below 0.02 rad/s).
"""
from __future__ import annotations

import argparse
import json
import os
import sys
import tempfile
import time
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")
sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

GOAL_TPS = 200.0
PROTOTYPE_TPS = 217.0


def throughput(episodes: int, steps: int, jobs: int) -> dict:
    from sim.dataset import play_name, run_jobs

    with tempfile.TemporaryDirectory() as d:
        specs = [("play", {"seed": 900000 + i, "steps": steps, "image_size": 128}, Path(d) / play_name(9, i))
                 for i in range(episodes)]
        t0 = time.perf_counter()
        res = run_jobs(specs, jobs, 90)
        wall = time.perf_counter() - t0
        one = specs[:1]
        one = [(k, kw, p.with_name("one_" + p.name)) for k, kw, p in one]
        t1 = time.perf_counter()
        run_jobs(one, 1, 90)
        wall1 = time.perf_counter() - t1
    n = sum(r["steps"] for r in res)
    return {"transitions": n, "jobs": jobs, "seconds": round(wall, 2), "transitions_per_s": round(n / wall, 1),
            "one_process_per_s": round(steps / wall1, 1)}


def render_ms(frames: int = 60) -> dict:
    import mujoco
    import numpy as np

    from sim.scene import SceneOptions, build_xml

    out = {}
    xml = build_xml(SceneOptions(image_size=128))
    default = xml.replace('<quality shadowsize="0" offsamples="0" numslices="12" numstacks="6" numquads="1"/>', "")
    default = default.replace('castshadow="false"', 'castshadow="true"')
    default = default.replace('type="box" size="3 3 0.01" pos="0 0 -0.76"', 'type="plane" size="3 3 0.1" pos="0 0 -0.75"')
    for name, x in (("fast", xml), ("mujoco_default", default)):
        m = mujoco.MjModel.from_xml_string(x)
        d = mujoco.MjData(m)
        mujoco.mj_forward(m, d)
        r = mujoco.Renderer(m, 128, 128)
        r.update_scene(d, camera="external")
        r.render()
        t = time.perf_counter()
        for _ in range(frames):
            r.update_scene(d, camera="external")
            img = r.render()
        out[name] = round((time.perf_counter() - t) / frames * 1e3, 3)
        r.close()
        assert img.shape == (128, 128, 3) and np.isfinite(img).all()
    out["speedup"] = round(out["mujoco_default"] / out["fast"], 1)
    return out


def _expert_rates(task: str, seeds: list[int]) -> tuple[str, float, float]:
    from sim.env import KitchenEnv
    from sim.operator import Expert

    env = KitchenEnv(image_size=16)
    ok, steps = [], []
    for s in seeds:
        env.reset(task, s)
        ex = Expert(env, s)
        for i in range(env.max_steps()):
            env.step(ex.act())
            if env.success():
                break
        ok.append(env.success())
        steps.append(i + 1)
    return task, sum(ok) / len(ok), sum(steps) / len(steps)


def _hand_rate(task: str, seeds: list[int]) -> tuple[str, float]:
    from sim.handdemo import hand_demo

    ok = [all(hand_demo(task, s, image_size=16).extra["success"].values()) for s in seeds]
    return task, sum(ok) / len(ok)


def _play_stats(seeds: list[int], steps: int = 150) -> dict:
    """Task-primitive attempts in play logs that reached their detector, and how still the pauses are."""
    import numpy as np

    from sim.play import play_episode
    from sim.primitives import PLAY_LABELS

    ok: dict[str, list[float]] = {}
    still, moving = [], []
    for s in seeds:
        b = play_episode(s, steps, image_size=16)
        prim, tid = b.sim["primitive_index"][:, 0].astype(int), b.sim["task_id"][:, 0].astype(int)
        speed = np.linalg.norm(b.joint_vel_rad_s, axis=1)  # (T,) rad/s
        for k in np.unique(prim[prim >= 0]):
            idx = np.flatnonzero(prim == k)
            if idx[-1] < len(prim) - 1 and "primitive_success" in b.sim:  # not cut by the episode end
                ok.setdefault(PLAY_LABELS[tid[idx[0]]], []).append(float(b.sim["primitive_success"][idx[0], 0]))
            moving += speed[idx[1:]].tolist()
        still += [speed[t] for t in range(1, len(prim)) if prim[t] < 0 and prim[t - 1] < 0]
    from sim.tasks import DETECTORS

    return {"attempt_success": {n: [round(sum(v) / len(v), 3), len(v)] for n, v in sorted(ok.items()) if n in DETECTORS},
            "pause_frames_below_0.01_rad_s": round(float(np.mean(np.asarray(still) < 0.01)), 4),
            "primitive_frames_below_0.02_rad_s": round(float(np.mean(np.asarray(moving) < 0.02)), 4),
            "episodes": len(seeds)}


def success_rates(n_seeds: int, jobs: int, hand_seeds: int = 10, play_logs: int = 16, play_steps: int = 150) -> dict:
    from sim.tasks import PRIMITIVE_TASKS, WORLD_TASKS

    seeds = list(range(10_000, 10_000 + n_seeds))
    with ProcessPoolExecutor(jobs, mp_context=get_context("spawn")) as ex:
        fut = [ex.submit(_expert_rates, t, seeds) for t in PRIMITIVE_TASKS]
        fut.append(ex.submit(_expert_rates, "cook", seeds[:max(n_seeds // 2, 1)]))
        hand = [ex.submit(_hand_rate, t, list(range(2000, 2000 + hand_seeds))) for t in WORLD_TASKS["kitchen"]]
        play = [ex.submit(_play_stats, list(range(20_000 + i, 20_000 + play_logs, jobs)), play_steps) for i in range(jobs)]
        expert = {t: {"success": round(r, 3), "mean_steps": round(s, 1)} for t, r, s in (f.result() for f in fut)}
        hands = {t: round(r, 3) for t, r in (f.result() for f in hand)}
    expert["_seeds"] = {"primitives": n_seeds, "cook": max(n_seeds // 2, 1)}
    hands["_seeds"] = hand_seeds
    parts = [f.result() for f in play]
    merged: dict[str, list] = {}
    for p in parts:
        for n, (r, c) in p["attempt_success"].items():
            a = merged.setdefault(n, [0.0, 0])
            a[0], a[1] = a[0] + r * c, a[1] + c
    stats = {"attempt_success": {n: [round(a / c, 3), c] for n, (a, c) in sorted(merged.items())},
             "episodes": sum(p["episodes"] for p in parts), "steps": play_steps}
    for k in ("pause_frames_below_0.01_rad_s", "primitive_frames_below_0.02_rad_s"):
        stats[k] = round(sum(p[k] * p["episodes"] for p in parts) / stats["episodes"], 4)
    return {"expert": expert, "hand_demo": hands, "play": stats}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=8)
    ap.add_argument("--steps", type=int, default=150)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", type=int, default=50)
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--smoke", action="store_true", help="tiny sizes, a few seconds (tests/bench/test_smoke.py): "
                    "1 episode of 10 steps, 1 seed per task, 1 hand demo seed and 1 short play log")
    a = ap.parse_args()
    small = dict(hand_seeds=1, play_logs=1, play_steps=20) if a.smoke else {}
    if a.smoke:
        a.episodes, a.steps, a.jobs, a.seeds = 1, 10, 1, 1
    tp = throughput(a.episodes, a.steps, a.jobs)
    rd = render_ms(5 if a.smoke else 60)
    sr = success_rates(a.seeds, a.jobs, **small)
    res = {"throughput": tp, "render_ms_per_frame": rd, "success": sr,
           "ratio_vs_goal": round(tp["transitions_per_s"] / GOAL_TPS, 2),
           "ratio_vs_prototype": round(tp["transitions_per_s"] / PROTOTYPE_TPS, 2)}
    if a.json:
        print(json.dumps(res, indent=1))
        return 0
    print(f"play throughput ({a.jobs} processes, 128x128, 2 cameras, MCAP written): "
          f"{tp['transitions_per_s']} transitions/s ({tp['transitions']} in {tp['seconds']} s); "
          f"one process {tp['one_process_per_s']}/s")
    print(f"  ratio vs goal {GOAL_TPS:.0f}/s: {res['ratio_vs_goal']}x   vs prototype {PROTOTYPE_TPS:.0f}/s: "
          f"{res['ratio_vs_prototype']}x")
    print(f"render 128x128: fast {rd['fast']} ms/frame, MuJoCo defaults {rd['mujoco_default']} ms/frame "
          f"({rd['speedup']}x faster)")
    print("expert success per task (seeds: " + json.dumps(sr["expert"].pop("_seeds")) + ")")
    for t, v in sr["expert"].items():
        print(f"  {t:20s} {v['success']:.3f}  ({v['mean_steps']} steps)")
    print(f"hand-demo success per task ({sr['hand_demo'].pop('_seeds')} seeds)")
    for t, v in sr["hand_demo"].items():
        print(f"  {t:20s} {v:.3f}")
    pl = sr["play"]
    print(f"play data ({pl['episodes']} episodes x {pl['steps']} steps): task-primitive attempts reaching their detector")
    for t, (r, c) in pl["attempt_success"].items():
        print(f"  {t:20s} {r:.3f}  ({c} attempts)")
    print(f"  pause frames (after the first) with joint speed < 0.01 rad/s: {pl['pause_frames_below_0.01_rad_s']}; "
          f"primitive frames (after the first) < 0.02 rad/s: {pl['primitive_frames_below_0.02_rad_s']}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
