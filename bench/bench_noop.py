"""No-op rebuild time: with nothing changed, `hand run` over N logs must take < 1 s.

Builds N small play logs (public writers), runs ingest once, then times the real CLI in a
subprocess (Python start-up included) doing nothing, against the first run that built them (the
baseline: the same command with everything to do). Usage: python bench/bench_noop.py [N] [--smoke]
"""
from __future__ import annotations

import os
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def main(n: int = 200, repeats: int = 5) -> None:
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    tmp = Path(tempfile.mkdtemp(prefix="hand-bench-noop-"))
    play = tmp / "play"
    for i in range(n):
        write_mcap(play / f"play_{i:04d}.mcap", synthetic_play(seed=i, n_frames=8, width=32, height=32),
                   image_format="png")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    base = [sys.executable, "-m", "pipeline.cli.main", "--store", str(tmp / "store")]
    data = ["--play", str(play), "--hand", str(tmp / "hand")]
    # The ingest-only figure, then every per-log stage plus the index and the tracking report.
    for targets in (["ingest"], ["index", "report_tracking"]):
        hand = base + ["run", *targets, *data, "--no-viz"]
        t0 = time.perf_counter()
        first = subprocess.run(hand, capture_output=True, text=True, env=env, cwd=ROOT)
        build_s = time.perf_counter() - t0
        if first.returncode != 0:
            sys.exit(f"first run of {targets} failed:\n{first.stdout}\n{first.stderr}")
        times = []
        for _ in range(repeats):
            t0 = time.perf_counter()
            r = subprocess.run(hand, capture_output=True, text=True, env=env, cwd=ROOT)
            times.append(time.perf_counter() - t0)
            if r.returncode != 0 or "ran" in r.stdout:
                sys.exit(f"no-op run was not a no-op:\n{r.stdout}\n{r.stderr}")
        best, med = min(times), statistics.median(times)
        what = " ".join(targets)
        print(f"first `hand run {what}` over {n} logs: {build_s:.2f} s")
        print(f"no-op `hand run {what}` over {n} logs: median {med:.3f} s, best {best:.3f} s "
              f"(goal < 1 s: {'ok' if med < 1 else 'MISSED'}); ratio no-op / first run {med / build_s:.2f}x")
    st_times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = subprocess.run(base + ["status", *data], capture_output=True, text=True, env=env, cwd=ROOT)
        st_times.append(time.perf_counter() - t0)
        if r.returncode != 0 or f"{n} done" not in r.stdout:
            sys.exit(f"status did not report {n} done:\n{r.stdout}\n{r.stderr}")
    shutil.rmtree(tmp, ignore_errors=True)
    print(f"`hand status` (whole graph, plans every node) over {n} logs: median {statistics.median(st_times):.3f} s")

if __name__ == "__main__":
    if "--smoke" in sys.argv[1:]:  # 4 logs, one no-op run each
        main(4, repeats=1)
    else:
        main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
