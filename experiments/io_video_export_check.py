"""Issue 13 done-when, end to end on a sim store: an MP4 hand demo in, a LeRobot dataset and an ONNX
policy out, each validated. Needs a store with play stages and a base (e.g. `make smoke`).

    .venv/bin/python experiments/io_video_export_check.py --store .hand/smoke --config configs/smoke.toml

1. writes ``data/io_check/demo.mp4`` from a sim press_button hand demo (test seed 5000) with PyAV,
   at a variable frame rate and with a 90-degree rotation flag (frames stored turned, flag undoes it);
2. ``hand adapt demo.mp4 --task press_button``;
3. ``hand export lerobot demo.mp4 --out data/io_check/lerobot`` and checks the folder against the
   v3.0 layout with pyarrow + PyAV (counts, index ranges, video frames vs data rows, weights);
4. ``hand export onnx demo.mp4 --out data/io_check/policy.onnx`` and runs it in onnxruntime on a
   batch of real demo frames.
Prints each command's wall time and every figure it checks; exits non-zero on a failed check.
"""
from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))


def sh(hand: list[str], *args: str) -> tuple[float, str]:
    t0 = time.perf_counter()
    r = subprocess.run([*hand, *args], capture_output=True, text=True, cwd=ROOT)
    dt = time.perf_counter() - t0
    print(f"$ hand {' '.join(args)}   ({dt:.1f} s, rc {r.returncode})")
    print("  " + r.stdout.strip().replace("\n", "\n  "))
    if r.returncode:
        print(r.stderr[-3000:])
        sys.exit(f"FAILED: hand {args[0]}")
    return dt, r.stdout


def check(cond: bool, what: str) -> None:
    print(f"  [{'ok' if cond else 'FAIL'}] {what}")
    if not cond:
        sys.exit(f"FAILED: {what}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--store", default=".hand/smoke")
    ap.add_argument("--config", default="configs/smoke.toml")
    ap.add_argument("--out", default="data/io_check")
    a = ap.parse_args()
    from pipeline.export.video import write_video
    from sim.handdemo import hand_demo
    from sim.seeds import TEST_DEMO_SEEDS

    out = ROOT / a.out
    out.mkdir(parents=True, exist_ok=True)
    seed = TEST_DEMO_SEEDS[0]
    b = hand_demo("press_button", seed=seed, image_size=128, cameras=("external",))
    gaps = np.random.default_rng(seed).integers(28, 75, len(b.t_ns)) * 1_000_000  # 13-36 fps
    t_ns = np.concatenate([[0], np.cumsum(gaps[1:])])
    demo = write_video(out / "demo.mp4", b.frames["external"], t_ns, rotation_deg=90)
    print(f"wrote {demo}: {len(t_ns)} frames, {t_ns[-1] / 1e9:.2f} s, VFR, rotation flag 90, "
          f"{demo.stat().st_size / 1e3:.0f} kB (sim seed {seed}, test split)")

    hand = [str(ROOT / ".venv/bin/hand"), "--store", a.store, "--config", a.config]
    sh(hand, "adapt", str(demo), "--task", "press_button")

    ds = out / "lerobot"
    if ds.exists():
        import shutil

        shutil.rmtree(ds)
    sh(hand, "export", "lerobot", str(demo), "--task", "press_button", "--out", str(ds))
    import av
    import pyarrow.parquet as pq

    info = json.loads((ds / "meta/info.json").read_text())
    check(info["codebase_version"] == "v3.0", "info.json codebase_version v3.0")
    data = pq.read_table(ds / info["data_path"].format(chunk_index=0, file_index=0)).to_pydict()
    eps = pq.read_table(ds / "meta/episodes/chunk-000/file-000.parquet").to_pylist()
    tasks = pq.read_table(ds / "meta/tasks.parquet").to_pydict()
    check(len(eps) == info["total_episodes"] and len(data["index"]) == info["total_frames"],
          f"{info['total_episodes']} episodes, {info['total_frames']} frames as info.json says")
    check(tasks == {"task_index": [0], "task": ["press_button"]}, "meta/tasks.parquet holds the demo's task")
    check(all(e["tasks"] == ["press_button"] for e in eps), "every episode's task is press_button")
    ok = all(e["dataset_to_index"] - e["dataset_from_index"] == e["length"] for e in eps)
    check(ok and eps[-1]["dataset_to_index"] == len(data["index"]), "episode index ranges tile the data rows")
    w = np.asarray(data["retrieval.weight"])
    per_ep = [w[e["dataset_from_index"]:e["dataset_to_index"]] for e in eps]
    check(all(np.allclose(x, e["hand/weight"], rtol=1e-6) for x, e in zip(per_ep, eps)), "retrieval.weight per frame = its window's weight")
    print(f"  weights: min {w.min():.3f}  max {w.max():.3f}  over {len(eps)} windows")
    for key, ft in info["features"].items():
        if ft["dtype"] != "video":
            continue
        with av.open(str(ds / info["video_path"].format(video_key=key, chunk_index=0, file_index=0))) as c:
            n = sum(1 for _ in c.decode(c.streams.video[0]))
        check(n == info["total_frames"], f"{key}: {n} video frames = data rows")

    onnx_path = out / "policy.onnx"
    sh(hand, "export", "onnx", str(demo), "--task", "press_button", "--out", str(onnx_path))
    import onnxruntime as ort

    sess = ort.InferenceSession(str(onnx_path), providers=["CPUExecutionProvider"])
    props = {k: json.loads(v) for k, v in sess.get_modelmeta().custom_metadata_map.items()}
    io = props["hand.io"]
    v, s = len(io["inputs"]["frames"]["cameras"]), io["inputs"]["frames"]["shape"][2]
    import cv2

    views = np.stack([cv2.resize(f, (s, s), interpolation=cv2.INTER_AREA) for f in b.frames["external"][:8]])
    frames = np.repeat(views[:, None], v, 1)  # (8, V, S, S, 3): the demo frames in every view slot
    proprio = np.zeros((8, io["inputs"]["proprio"]["shape"][1]), np.float32)
    (act,) = sess.run(["action"], {"frames": frames, "proprio": proprio})
    check(list(act.shape[1:]) == io["outputs"]["action"]["shape"][1:] and np.all(np.isfinite(act)),
          f"onnxruntime runs a batch of 8: action {act.shape}, finite")
    print(f"  metadata: task {props.get('hand.task')!r}, method {props.get('hand.method')!r}, io {json.dumps(io)[:160]}...")
    print("all checks passed")


if __name__ == "__main__":
    main()
