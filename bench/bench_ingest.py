"""Ingest throughput as a ratio to the floor, both measured in this run on the same logs.

Each side is timed 3 times, interleaved, and the best run is kept (the machine is shared).
Floor: iterate the same MCAP files with the mcap library (ROS 2 decoder factory) and decode
every JPEG with OpenCV -- the least any MCAP/JPEG ingest must do. Project: the ingest stage's
``run`` on each log (read, check, decode, resize to 128x128, align joints/actions), in process,
and the real CLI `hand run ingest -j 1 --no-viz` (store writes included, Python start-up not).
Usage: python bench/bench_ingest.py [N_LOGS] [FRAMES] [SIZE_PX] [--smoke]   (--smoke: 1 log, 6 frames, 32 px, one round)
"""
from __future__ import annotations

import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def floor(paths: list[Path]) -> tuple[float, int]:
    import cv2
    import numpy as np
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    t0 = time.perf_counter()
    n = 0
    for p in paths:
        with open(p, "rb") as f:
            for _, channel, _, msg in make_reader(f, decoder_factories=[DecoderFactory()]).iter_decoded_messages():
                if channel.topic.startswith("/camera/"):
                    img = cv2.imdecode(np.frombuffer(msg.data, np.uint8), cv2.IMREAD_COLOR)
                    n += img is not None
    return time.perf_counter() - t0, n


def project(paths: list[Path], **params) -> float:
    from pipeline.stage import RawLog
    from pipeline.stages import ingest

    p = ingest.IngestParams(**params)
    t0 = time.perf_counter()
    for i, path in enumerate(paths):
        ingest.run(p, {"raw": RawLog(path, f"{i:064x}", "play")})
    return time.perf_counter() - t0


def main(n_logs: int = 6, frames: int = 200, size: int = 256, rounds: int = 3) -> None:
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    tmp = Path(tempfile.mkdtemp(prefix="hand-bench-ingest-"))
    try:
        paths = [write_mcap(tmp / "play" / f"p{i}.mcap", synthetic_play(
            seed=i, n_frames=frames, width=size, height=size, cameras=("external", "over_shoulder")))
            for i in range(n_logs)]
        n_img = n_logs * frames * 2
        project(paths[:1])  # warm caches and imports for both sides
        floor(paths[:1])
        f_runs, p_runs = [], []
        for _ in range(rounds):  # interleaved, best of 3: the machine is shared
            f_s, n = floor(paths)
            assert n == n_img, (n, n_img)
            f_runs.append(f_s)
            p_runs.append(project(paths))
        f_s, p_s = min(f_runs), min(p_runs)
        mb = sum(p.stat().st_size for p in paths) / 1e6
        print(f"{n_logs} logs, {n_img} JPEG frames {size}x{size} (2 cameras), {mb:.1f} MB")
        print(f"floor (mcap iterate + ros2 decode + cv2.imdecode): {f_s:.3f} s = {n_img / f_s:.0f} frames/s")
        print(f"ingest stage in process:                         {p_s:.3f} s = {n_img / p_s:.0f} frames/s, "
              f"ratio to floor {p_s / f_s:.2f}x")
        cmd = [sys.executable, "-c", "import sys, time; from pipeline.cli.main import main; t = time.perf_counter(); "
               "rc = main(sys.argv[1:]); print(f'SECONDS {time.perf_counter() - t:.3f}'); sys.exit(rc)",
               "--store", str(tmp / "store"), "--set", "run.progress=false", "run", "ingest", "-j", "1", "--no-viz",
               "--play", str(tmp / "play"), "--hand", str(tmp / "hand")]
        r = subprocess.run(cmd, capture_output=True, text=True, cwd=ROOT)
        if r.returncode != 0:
            sys.exit(r.stderr)
        cli_s = float(r.stdout.split("SECONDS")[1])
        print(f"`hand run ingest -j 1` (store writes incl.):      {cli_s:.3f} s, ratio to floor {cli_s / f_s:.2f}x")
    finally:
        shutil.rmtree(tmp, ignore_errors=True)


if __name__ == "__main__":
    if "--smoke" in sys.argv[1:]:
        main(1, 6, 32, rounds=1)
    else:
        main(*(int(a) for a in sys.argv[1:4]))
