"""Does a video hand demo retrieve what the MCAP of the same frames retrieves? (smoke store)

    .venv/bin/python experiments/io_video_vs_mcap_retrieval.py --store .hand/smoke --config configs/smoke.toml

Writes one sim press_button demo per test seed given as an MP4 (PyAV, VFR, rotation flag 90) and as
MCAPs (JPEG q90 and PNG, same times), exports both with `hand export lerobot`, and prints how many of the
retrieved windows (play log, start, end) the two share, beside how many a lossless (PNG) MCAP of
the same frames shares with each: the yardstick for how much any re-encoding moves retrieval.
"""
from __future__ import annotations

import argparse
import dataclasses
import os
import shutil
import subprocess
import sys
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def windows(hand, demo: Path, out: Path) -> set:
    import pyarrow.parquet as pq

    shutil.rmtree(out, ignore_errors=True)
    r = subprocess.run([*hand, "export", "lerobot", str(demo), "--task", "press_button", "--out", str(out)],
                       capture_output=True, text=True, cwd=ROOT)
    if r.returncode:
        sys.exit(r.stderr[-2000:])
    eps = pq.read_table(out / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    return {(e["hand/play_log"], e["hand/from_frame"], e["hand/to_frame"]) for e in eps}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--store", default=".hand/smoke")
    ap.add_argument("--config", default="configs/smoke.toml")
    ap.add_argument("--seeds", type=int, nargs="+", default=[5000, 5001, 5002])
    a = ap.parse_args()
    from pipeline.export.video import write_video
    from pipeline.logs.write import write_mcap
    from sim.handdemo import hand_demo
    from sim.seeds import split_of

    hand = [str(ROOT / ".venv/bin/hand"), "--store", a.store, "--config", a.config]
    out = ROOT / "data/io_check/vs"
    for seed in a.seeds:
        assert split_of(seed) == "test"
        b = hand_demo("press_button", seed=seed, image_size=128, cameras=("external",))
        gaps = np.random.default_rng(seed).integers(28, 75, len(b.t_ns)) * 1_000_000
        b = dataclasses.replace(b, t_ns=b.t_ns[0] + np.concatenate([[0], np.cumsum(gaps[1:])]))
        mp4 = write_video(out / f"demo_{seed}.mp4", b.frames["external"], b.t_ns, rotation_deg=90)
        mc = write_mcap(out / f"demo_{seed}.mcap", b)
        png = write_mcap(out / f"demo_{seed}_png.mcap", b, image_format="png")
        wv, wm = windows(hand, mp4, out / f"lr_v{seed}"), windows(hand, mc, out / f"lr_m{seed}")
        wp = windows(hand, png, out / f"lr_p{seed}")
        # the yardstick: how much two lossless/lossy encodings of the same frames agree in MCAP alone
        print(f"seed {seed}: shared windows of 25 -- video vs MCAP-jpeg {len(wv & wm)}, video vs MCAP-png "
              f"{len(wv & wp)}, MCAP-jpeg vs MCAP-png {len(wm & wp)}")


if __name__ == "__main__":
    main()
