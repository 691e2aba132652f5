"""Hand-demo segmentation on dev demos: true subtask switches vs cuts at the hand's slow-downs.

    .venv/bin/python experiments/diag_hand_pauses.py --config configs/dev.toml [--set stages.segment.hand_slow_frac=0.4]

Reads the tracks and ground truth a run left in the store, cuts every multi-step hand demo with
``pipeline.tracking.hand_pauses`` under the config's segment params and prints, per demo, the true
switches, the cuts, the speed at each, and the boundary F1 (+-2 frames) pooled per task.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config import build, parse_set  # noqa: E402
from pipeline.project import load_project  # noqa: E402
from pipeline.runner import status  # noqa: E402
from pipeline.stages.segment import SegmentParams  # noqa: E402
from pipeline.tracking.hand_pauses import hand_speed, pause_cuts  # noqa: E402
from pipeline.tracking.scoring import f1, match_boundaries, true_switches  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--set", action="append", default=[], dest="sets")
    ap.add_argument("--no-hint", action="store_true", help="ignore the demos' n_subtasks")
    a = ap.parse_args()
    cfg = load_project(a.config, None, **parse_set(a.sets)) if a.sets else load_project(a.config)
    p = build(SegmentParams, cfg.stage_params("segment"), "stages.segment")
    st = open_store(a.store)
    plan = status(st, cfg, ["track", "groundtruth", "ingest"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    pooled: dict[str, list[int]] = {}
    for lg in sorted((lg for r in ("demo", "probe") for lg in plan.logs.get(r, [])), key=lambda x: x.path.name):
        gt = get(plan.out["groundtruth"][lg.log_id].output)
        true = true_switches(gt.arrays["primitive_index"])
        if not true or (gt.meta.get("scene") or {}).get("ood") or (gt.meta.get("scene") or {}).get("camera_shift_deg"):
            continue
        xy = get(plan.out["track"][lg.log_id].output).arrays["xy_px"]
        n = len(true) + 1
        cuts = pause_cuts(xy, None if a.no_hint else n, p.hand_slow_frac, p.hand_smooth_steps, p.hand_min_len_steps)
        v = hand_speed(xy, p.hand_smooth_steps)
        tp, fp, fn = match_boundaries(cuts, true, 2)
        task = next((t for t in ("cook",) if lg.path.name.startswith(f"hand_{t}_")), lg.path.name)
        c = pooled.setdefault(task, [0, 0, 0])
        for i, x in enumerate((tp, fp, fn)):
            c[i] += x
        print(f"{lg.path.name}: T={len(xy)} median speed {np.median(v):.2f} px/frame")
        print(f"  true {true} speed {[round(float(v[t]), 2) for t in true]}")
        print(f"  cuts {cuts} speed {[round(float(v[t]), 2) for t in cuts]}  F1 {f1(tp, fp, fn)}")
    for task, c in pooled.items():
        print(f"{task}: pooled F1 {f1(*c):.3f} (tp, fp, fn) = {c}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
