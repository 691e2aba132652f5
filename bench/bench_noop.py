"""No-op rebuild time: with nothing changed, `hand run ingest` over N logs must take < 1 s.

Builds N small play logs (public writers), runs ingest once, then times the real CLI in a
subprocess (Python start-up included) doing nothing. Usage: python bench/bench_noop.py [N]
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
    hand = [sys.executable, "-m", "pipeline.cli.main", "--store", str(tmp / "store"), "run", "ingest",
            "--play", str(play), "--hand", str(tmp / "hand"), "--no-viz"]
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    t0 = time.perf_counter()
    first = subprocess.run(hand, capture_output=True, text=True, env=env, cwd=ROOT)
    build_s = time.perf_counter() - t0
    if first.returncode != 0:
        sys.exit(f"first ingest failed:\n{first.stdout}\n{first.stderr}")
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = subprocess.run(hand, capture_output=True, text=True, env=env, cwd=ROOT)
        times.append(time.perf_counter() - t0)
        if r.returncode != 0 or "ran" in r.stdout:
            sys.exit(f"no-op run was not a no-op:\n{r.stdout}\n{r.stderr}")
    status = [c if c != "run" else "status" for c in hand if c != "--no-viz"]
    st_times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        r = subprocess.run(status, capture_output=True, text=True, env=env, cwd=ROOT)
        st_times.append(time.perf_counter() - t0)
        if r.returncode != 0 or f"{n} done" not in r.stdout:
            sys.exit(f"status did not report {n} done:\n{r.stdout}\n{r.stderr}")
    shutil.rmtree(tmp, ignore_errors=True)
    best, med = min(times), statistics.median(times)
    print(f"first ingest of {n} logs: {build_s:.2f} s")
    print(f"no-op `hand run ingest` over {n} logs: median {med:.3f} s, best {best:.3f} s "
          f"(goal < 1 s: {'ok' if med < 1 else 'MISSED'})")
    print(f"`hand status ingest` over {n} logs: median {statistics.median(st_times):.3f} s")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200)
