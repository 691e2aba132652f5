"""Is the touch stage's contact point on the block that the sub-trajectory went to? (issue 14, dev)

For every block-reaching sub-trajectory (play: reach_green_block, touch_block, push_block,
pick_place_block; hand: the reach demos) it projects each block's centre at the sub-trajectory's
first frame into the tracking camera and measures, in px at the log's image size:

- the distance from the touch stage's contact point (``touch.xy_px``) to the block the segment's
  ground truth went to, and to the nearest other block;
- how often the right block is the nearest one (what a per-object cue could get at best from
  this point);
- the offset (contact point - true block), whose mean says whether the point sits systematically
  above or beside the object.

The projection is a DLT fit of the log's own ground truth (``point_xyz`` -> ``px/<camera>``), so it
holds for shifted cameras too. Ground truth is used for scoring only.

    .venv/bin/python experiments/diag_touch_point.py --store .hand/store --config configs/dev.toml

(run from a clone whose `.hand/store` was built with configs/dev.toml)
"""
from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.project import load_project  # noqa: E402
from pipeline.retrieval import labels as L  # noqa: E402
from pipeline.retrieval.scoring import condition  # noqa: E402
from pipeline.runner import status  # noqa: E402
from pipeline.stages.touch import split, tip_colour  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from sim.scene import SceneOptions  # noqa: E402
from sim.world import object_columns  # noqa: E402
from stores import open_store  # noqa: E402

BLOCKS = ("green_block", "red_block", "blue_block")
BLOCK_TASKS = ("reach_green_block", "touch_block", "push_block", "pick_place_block")


def dlt(xyz: np.ndarray, px: np.ndarray) -> np.ndarray:
    """(3, 4) projection fitted to world points (N, 3) m and their pixels (N, 2)."""
    ok = np.isfinite(xyz).all(1) & np.isfinite(px).all(1)
    X, u = xyz[ok], px[ok]
    rows = []
    for (x, y, z), (a, b) in zip(X, u):
        rows.append([x, y, z, 1, 0, 0, 0, 0, -a * x, -a * y, -a * z, -a])
        rows.append([0, 0, 0, 0, x, y, z, 1, -b * x, -b * y, -b * z, -b])
    _, _, vt = np.linalg.svd(np.asarray(rows))
    return vt[-1].reshape(3, 4)


def proj(P: np.ndarray, xyz: np.ndarray) -> np.ndarray:
    h = np.c_[xyz, np.ones(len(xyz))] @ P.T
    return h[:, :2] / h[:, 2:3]


def columns(gt: Artefact) -> list[str]:
    """The names of the ground truth's ``objects`` columns (sim.world.object_columns)."""
    return object_columns(SceneOptions(ood=bool((gt.meta.get("scene") or {}).get("ood"))))


def target_block(gt: Artefact, a: int, b: int) -> str:
    """The block the tool centre comes closest to in frames [a, b)."""
    obj = np.asarray(gt.arrays["objects"], float)
    cols = columns(gt)
    tcp = np.asarray(gt.arrays["point_xyz"], float)
    best, dist = None, np.inf
    for blk in BLOCKS:
        i = cols.index(f"{blk}.x")
        d = np.linalg.norm(tcp[a:b] - obj[a:b, i:i + 3], axis=1).min()
        if d < dist:
            best, dist = blk, d
    return best


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--tip-distances", default=None, metavar="TASK",
                    help="also print the squared tip-window distances from each standard TASK demo to the play "
                         "sub-trajectories, by label")
    ap.add_argument("--play-offset", default="0,0", help="dx,dy px at 128 px added to play contact points")
    ap.add_argument("--hand-offset", default="0,0", help="the same for hand logs")
    a = ap.parse_args()
    shift = {"play": np.array(a.play_offset.split(","), float), "hand": np.array(a.hand_offset.split(","), float)}
    cfg, st = load_project(a.config), open_store(a.store)
    plan = status(st, cfg, ["groundtruth", "touch", "paths"])
    get = lambda node, lid: Artefact.from_bytes(st.get(plan.out[node][lid].output))  # noqa: E731
    stats = defaultdict(list)  # group -> [(d_right, d_other, dx, dy)]
    empty = defaultdict(list)  # (condition, label) -> [tip window holds no colour]
    tips = {"play": [], "demo": []}  # (label, (D,) touch histogram): play segments; the TASK demos' first
    for role in ("play", "demo", "probe"):
        for lg in plan.logs.get(role, []):
            lid = lg.log_id
            gt, tc, pa = get("groundtruth", lid), get("touch", lid), get("paths", lid)
            cols = columns(gt)
            cam = tc.meta.get("camera") or "front"
            key = f"px/{cam}" if f"px/{cam}" in gt.arrays else next(k for k in gt.arrays if k.startswith("px/"))
            P = dlt(np.asarray(gt.arrays["point_xyz"], float), np.asarray(gt.arrays[key], float))
            ids, labels = L.task_ids(gt), list(gt.meta.get("labels", []))
            cond = condition(gt)[0] if role != "play" else "play"
            for s, (st_, en) in enumerate(np.asarray(pa.arrays["bounds"])):
                lab = L.window_label(ids, labels, int(st_), int(en))
                h = np.asarray(tc.arrays["hist"])[s]
                if role == "play":
                    tips["play"].append((lab, h))
                elif a.tip_distances and cond == "standard" and s == 0 and a.tip_distances in (lab, None):
                    tips["demo"].append((lid, h))
                tip_w = float(tc.meta.get("tip_weight") or 0)
                if tip_w > 0 and lab:
                    empty[(cond, lab)].append(tip_colour(h, tip_w) is None)
                if lab not in BLOCK_TASKS:
                    continue
                blk = target_block(gt, int(st_), int(en))
                obj = np.asarray(gt.arrays["objects"], float)[int(st_)]
                pts = {b: proj(P, obj[None, cols.index(f"{b}.x"):cols.index(f"{b}.x") + 3])[0] for b in BLOCKS}
                c = np.asarray(tc.arrays["xy_px"], float)[s] + shift["play" if role == "play" else "hand"]  # sim: 128 px
                d = {b: float(np.linalg.norm(c - p)) for b, p in pts.items()}
                other = min(v for b, v in d.items() if b != blk)
                off = c - pts[blk]
                stats[(cond, lab)].append((d[blk], other, off[0], off[1]))
    print(f"{'group':38s} {'n':>4s} {'right px':>9s} {'other px':>9s} {'nearest ok':>10s} {'offset dx,dy (std)':>24s}")
    for (cond, lab), v in sorted(stats.items()):
        v = np.asarray(v)
        print(f"{cond + ' ' + lab:38s} {len(v):4d} {np.median(v[:, 0]):9.1f} {np.median(v[:, 1]):9.1f} "
              f"{np.mean(v[:, 0] < v[:, 1]):10.0%} {v[:, 2].mean():+6.1f},{v[:, 3].mean():+6.1f} "
              f"({v[:, 2].std():4.1f},{v[:, 3].std():4.1f})")
    for lid, h in tips["demo"]:
        ht = split(h)[1]  # the tip window's part
        print(f"\n{a.tip_distances} demo {lid[:8]}: squared tip distances to the play sub-trajectories "
              f"(max {float(ht @ ht) * 2:.1f}), median [median where the play tip holds colour]")
        by = defaultdict(list)
        for lab, p in tips["play"]:
            pt = split(p)[1]
            by[lab].append((float(np.sum((ht - pt) ** 2)), np.linalg.norm(pt) >= 0.5 * np.linalg.norm(ht)))
        for lab, v in sorted(by.items(), key=lambda kv: str(kv[0])):
            d, full = np.array([x[0] for x in v]), np.array([x[1] for x in v])
            print(f"  {str(lab):24s} {len(v):4d} {np.median(d):6.2f} [{np.median(d[full]) if full.any() else np.nan:6.2f}]")
    if empty:
        print("\nsub-trajectories whose tip window holds (almost) no object colour (grey or dark under the tip: "
              "norm < half a full window's)")
        for (cond, lab), v in sorted(empty.items()):
            print(f"{cond + ' ' + lab:38s} {len(v):4d} {np.mean(v):6.0%}")


if __name__ == "__main__":
    main()
