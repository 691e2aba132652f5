"""Reprocess after one new play log (`make reprocess` = `hand watch --once`), smoke-sized data.

Project: the new log's per-log stages, its index part, the index, the retrievals and reports run;
fine-tunes re-run only where their retrieved windows changed; pretraining reads the play-set
snapshot, so it and the base evaluation stay cached. Baseline: what one new log cost before (every
play log was a pretraining input): the same pass after `hand playset advance`, which re-pretrains,
re-fine-tunes and re-evaluates everything. Prints both, the ratio, and which nodes ran.
Usage: python bench/bench_reprocess.py [--smoke]   (configs/smoke.toml sizes: 10 play logs, 4 demos, 1 probe;
--smoke: 3 play logs of 60 steps at 32 px, one demo task, no probes, HAND only, only
`watch --once evaluate.hand`, 2 training steps, 1 trial of 3 steps)
"""
from __future__ import annotations

import os
import re
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
SMOKE = "--smoke" in sys.argv[1:]
SMOKE_SETS = ["sim.episodes=3", "sim.steps_per_episode=60", "sim.image_size=32", "sim.demo_tasks=['reach_green_block']",
              "sim.cook_subtasks=1", "sim.probe_tasks=[]", "run.methods=['hand']", "stages.pretrain.steps=2",
              "stages.finetune.steps=2", "stages.evaluate.trials=1", "stages.evaluate.horizon=3"]
TARGETS = ["evaluate.hand"] if SMOKE else []  # smoke: only what HAND's evaluation needs


def hand(tmp: Path, *args: str) -> tuple[float, str]:
    sets = [f"dataset.play=['{tmp}/play']", f"dataset.demo=['{tmp}/hand']", f"dataset.probe=['{tmp}/probe']",
            "run.progress=false", *(SMOKE_SETS if SMOKE else [])]
    cmd = [sys.executable, "-m", "pipeline.cli.main", "--store", str(tmp / "store"), "--config",
           str(ROOT / "configs/smoke.toml"), *[a for s in sets for a in ("--set", s)], *args]
    t0 = time.perf_counter()
    r = subprocess.run(cmd, cwd=ROOT, capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)})
    dt = time.perf_counter() - t0
    if r.returncode != 0:
        sys.exit(f"{' '.join(args)} failed ({r.returncode}):\n{r.stdout[-3000:]}\n{r.stderr[-3000:]}")
    return dt, r.stdout


def ran(out: str) -> dict[str, int]:
    return {m.group(1): int(m.group(2)) for m in re.finditer(r"^(\S+)\s+ran (\d+),", out, re.M) if int(m.group(2))}


def main() -> None:
    tmp = Path(tempfile.mkdtemp(prefix="hand-bench-reprocess-"))
    src = ROOT / "data/smoke"
    if src.exists() and not SMOKE:
        for role in ("play", "hand", "probe"):
            shutil.copytree(src / role, tmp / role)
    else:
        hand(tmp, "sim", "data")
    first, _ = hand(tmp, "watch", "--once", *TARGETS)
    print(f"first run: {first:.1f} s (untimed setup)")
    more = ["--episodes", "4", "--steps", "60", "--image-size", "32"] if SMOKE else ["--episodes", "11", "--steps", "100"]
    hand(tmp, "sim", "play", *more, "--out", str(tmp / "play"))  # one more log
    project, out = hand(tmp, "watch", "--once", *TARGETS)
    print(f"project  (one new log, `hand watch --once`): {project:6.1f} s  ran: {ran(out)}")
    print("  " + "\n  ".join(line for line in out.splitlines() if " ran " in line))
    hand(tmp, "playset", "advance")
    baseline, out = hand(tmp, "watch", "--once", *TARGETS)
    print(f"baseline (every play log a pretraining input): {baseline:6.1f} s  ran: {ran(out)}")
    print(f"ratio baseline / project: {baseline / project:.1f}x")
    shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    main()
