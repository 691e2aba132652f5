"""What leaked Rerun recording streams cost a worker that has written many recordings.

The SDK never frees a Python ``RecordingStream``'s threads (rerun issue #2116). A `make demo`
worker writes one recording per task, thousands in all; this measures the CPU that their idle
threads burn, with the SDK's default batcher (a flush tick every 200 ms; the baseline) and with
the one ``viz.record`` uses (automatic flushing off), side by side, with the size of the last
recording written under each (the explicit ``flush()`` writes it either way).

    .venv/bin/python bench/bench_viz_threads.py [N_RECORDINGS] [--smoke]   (--smoke: 5 recordings, 0.5 s window)
"""
from __future__ import annotations

import json
import os
import subprocess
import sys
import tempfile

CHILD = r"""
import os, resource, sys, time
import rerun as rr
n, never, path, window_s = int(sys.argv[1]), sys.argv[2] == "1", sys.argv[3], float(sys.argv[4])
cfg = rr.ChunkBatcherConfig.NEVER() if never else None
for i in range(n):
    rec = rr.RecordingStream(application_id="hand", recording_id=f"r{i}", batcher_config=cfg)
    rec.save(path)
    rec.log("summary", rr.TextDocument(f"recording {i}"), static=True)
    rec.flush()
    del rec
time.sleep(0.5)
r0 = resource.getrusage(resource.RUSAGE_SELF); t0 = time.perf_counter()
time.sleep(window_s)
r1 = resource.getrusage(resource.RUSAGE_SELF); t1 = time.perf_counter()
cpu = (r1.ru_utime + r1.ru_stime) - (r0.ru_utime + r0.ru_stime)
print(len(os.listdir(f"/proc/{os.getpid()}/task")), cpu / (t1 - t0))
"""


def run(n: int, never: bool, window_s: float = 5.0) -> tuple[int, float, int]:
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "last.rrd")
        out = subprocess.run([sys.executable, "-c", CHILD, str(n), "1" if never else "0", path, str(window_s)],
                             capture_output=True, text=True, check=True).stdout.split()
        return int(out[0]), float(out[1]), os.path.getsize(path)


def main() -> None:
    smoke = "--smoke" in sys.argv[1:]
    args = [a for a in sys.argv[1:] if a != "--smoke"]
    n = 5 if smoke else int(args[0]) if args else 1000
    window_s = 0.5 if smoke else 5.0  # the idle CPU is measured over this window
    base, ours = run(n, False, window_s), run(n, True, window_s)
    print(json.dumps({"recordings": n, "threads": base[0],
                      "idle_cpu_cores_default_batcher": round(base[1], 4),
                      "idle_cpu_cores_viz_record": round(ours[1], 4),
                      "last_rrd_bytes": [base[2], ours[2]]}))
    ratio = base[1] / ours[1] if ours[1] > 0 else float("inf")
    print(f"{n} leaked recordings ({base[0]} threads): idle CPU {base[1]:.3f} cores with the default batcher, "
          f"{ours[1]:.4f} with viz.record's (ratio {ratio:.0f}x)")  # inf when ours is 0


if __name__ == "__main__":
    main()
