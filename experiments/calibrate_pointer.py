"""Calibrate the colour pointer on DEV data only: hand_offset_px, hand_gain, play_min_value.

    .venv/bin/hand --config configs/dev.toml run ingest groundtruth      # once
    .venv/bin/python experiments/calibrate_pointer.py [--config configs/dev.toml] [--play-logs 20]

Every figure here comes from dev demo seeds (sim/seeds.py DEV_DEMO_SEEDS) and the dev OOD scene
(sim/scene.py OOD_LOOKS[1]); the reported seeds and the test OOD scene are never read (the
script refuses a config whose demos are not dev seeds). Runs the ``point`` and ``track`` stages
in process on the ingested episodes, scores tracks against the ground truth
(``pipeline.tracking.scoring``), and prints:

1. ``hand_offset_px``: minus the median (track - truth) offset over the dev hand demos tracked
   with no offset (standard, shifted and OOD), i.e. the constant that centres the hand error;
2. ``hand_gain`` candidates: median px and share within 3 px on dev hand demos (OOD separately);
3. ``play_min_value`` candidates: the same on play logs (training data, not reported).
"""
from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config import build  # noqa: E402
from pipeline.project import load_project  # noqa: E402
from pipeline.runner import status  # noqa: E402
from pipeline.stages import point as P  # noqa: E402
from pipeline.stages import track as TR  # noqa: E402
from pipeline.tracking.scoring import log_kind, track_errors  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from sim.seeds import DEV_DEMO_SEEDS  # noqa: E402
from stores import open_store  # noqa: E402

HAND_GAINS = ((0.6, 1.5), (0.7, 1.5), (0.8, 1.3))
PLAY_MIN_VALUES = (0.4, 0.5, 0.6)


def residuals(ep: Artefact, gt: Artefact, point_over: dict, base: dict) -> tuple[np.ndarray, np.ndarray]:
    """(errors (n,) px, signed offsets (n, 2) px) of one log's track under the given point params."""
    pp = build(P.PointParams, {**base, **point_over}, "stages.point")
    pt = P.run(pp, {"episode": ep})
    tr = TR.run(TR.TrackParams(), {"episode": ep, "point": pt})
    cam = tr.meta.get("camera", "external")
    gt_px, vis = gt.arrays[f"px/{cam}"], gt.arrays[f"visible/{cam}"]
    ok = (np.asarray(vis).reshape(-1) > 0.5) & np.isfinite(gt_px).all(1)
    return track_errors(tr.arrays["xy_px"], gt_px, vis), (tr.arrays["xy_px"][ok] - gt_px[ok])


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--play-logs", type=int, default=20, help="play logs scored per play_min_value")
    a = ap.parse_args()
    cfg, st = load_project(a.config), open_store(a.store)
    plan = status(st, cfg, ["ingest", "groundtruth"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    hand = [lg for r in ("demo", "probe") for lg in plan.logs.get(r, [])]
    seeds = {int(m.group(1)) for lg in hand if (m := re.search(r"_s(\d+)\.mcap$", lg.path.name))}
    if not seeds or not seeds <= set(DEV_DEMO_SEEDS):
        raise SystemExit(f"demo seeds {sorted(seeds)} are not all dev seeds {DEV_DEMO_SEEDS}: calibrate on configs/dev.toml")
    base = {k: v for k, v in cfg.stage_params("point").items() if k != "hand_offset_px"}
    load = lambda lg: (get(plan.out["ingest"][lg.log_id].output), get(plan.out["groundtruth"][lg.log_id].output))  # noqa: E731
    hand_data = [(lg, *load(lg)) for lg in hand]
    kinds = {lg.log_id: log_kind("hand", gt.meta.get("scene") or {}) for lg, _, gt in hand_data}

    def score(over: dict, which) -> dict:
        out = {}
        for kind in sorted(set(kinds.values())):
            errs = [residuals(ep, gt, over, base)[0] for lg, ep, gt in which if kinds[lg.log_id] == kind]
            e = np.concatenate(errs) if errs else np.zeros(0)
            out[kind] = f"median {np.median(e):.2f} px, within 3 px {np.mean(e <= 3):.3f} ({len(errs)} logs)"
        return out

    offs = np.concatenate([residuals(ep, gt, {"hand_offset_px": (0.0, 0.0)}, base)[1] for _, ep, gt in hand_data])
    offset = tuple(round(float(v), 2) for v in -np.median(offs, axis=0))
    print(f"hand_offset_px = [{offset[0]:.2f}, {offset[1]:.2f}]  (minus the median track - truth offset, "
          f"{len(hand_data)} dev hand logs, {len(offs)} frames)", flush=True)
    e0, e1 = np.linalg.norm(offs, axis=1), np.linalg.norm(offs + np.asarray(offset), axis=1)
    print(f"all dev hand frames: median {np.median(e0):.2f} px without it, {np.median(e1):.2f} px with it "
          "(residuals shifted; the tracker follows the shifted query point)", flush=True)
    for g in HAND_GAINS:
        print(f"hand_gain {g}:", score({"hand_offset_px": offset, "hand_gain": g}, hand_data), flush=True)
    play = sorted(plan.logs.get("play", []), key=lambda lg: lg.path.name)[: a.play_logs]
    play_data = [(lg, *load(lg)) for lg in play]
    for v in PLAY_MIN_VALUES:
        e = np.concatenate([residuals(ep, gt, {"play_min_value": v}, base)[0] for _, ep, gt in play_data])
        print(f"play_min_value {v}: play median {np.median(e):.2f} px, within 3 px {np.mean(e <= 3):.3f} "
              f"({len(play_data)} logs)", flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
