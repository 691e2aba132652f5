"""From which door angles does play open the microwave? (issue 26: open fails where the door starts at
25-34 degrees, experiments/diag_grouped_rollout.out section open_microwave).

    .venv/bin/python experiments/diag_play_door.py [--config configs/affordances.toml] [--store .hand/store]

Counts play's open_microwave primitives by the door's angle in each one's first frame (ground truth's
``objects``, whose last columns are sim.world.FIXTURE_JOINTS), in 10-degree bins, beside the range
evaluation resets the door to (the world's ``door_deg``). With ``--retrieved``, also the door's angle in
the first frame of each window an open demo's fine-tune trains on (trainset.hand), beside the demo's own.
With ``--contact``, where the touch stage's contact point (its tip point, the goal cue's source) falls
for play's open sub-trajectories: its distance (px at 128 px) to the door handle projected at the
contact frame, to the handle in the sub-trajectory's first frame (where touch reads the colour), and to
the carrot there (projections: experiments/diag_touch_point.py's DLT fit of the log's ground truth).
"""
from __future__ import annotations

import collections
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))


def main() -> None:
    from experiments._dev_store import dev_parser

    ap = dev_parser(__doc__, "configs/affordances.toml")
    ap.add_argument("--retrieved", action="store_true", help="also the door angles of the open demos' training windows")
    ap.add_argument("--contact", action="store_true", help="also where touch's contact point falls for play's opens")
    a = ap.parse_args()

    import numpy as np

    from experiments._dev_store import open_plan
    from schemas.artefact import Artefact
    from sim.world import FIXTURE_JOINTS
    from sim.worlds import world_spec

    nodes = ["groundtruth"] + (["segment", "trainset.hand"] if a.retrieved else []) + (["touch", "paths"] if a.contact else [])
    cfg, st, plan = open_plan(a.config, a.store, a.set, nodes)
    play = {lg.log_id for lg in plan.logs["play"]}
    col = -len(FIXTURE_JOINTS) + list(FIXTURE_JOINTS).index("microwave_door")  # from the end of ``objects``
    angles = []
    for lid in sorted(play):
        g = Artefact.from_bytes(st.get(plan.out["groundtruth"][lid].output))
        labels = list(g.meta["labels"])
        if "open_microwave" not in labels:
            continue
        task = np.asarray(g.arrays["task_id"]).reshape(-1).astype(int)
        prim = np.asarray(g.arrays["primitive_index"]).reshape(-1).astype(int)
        obj = np.asarray(g.arrays["objects"])
        for p in np.unique(prim[task == labels.index("open_microwave")]):
            angles.append(float(np.degrees(obj[int(np.flatnonzero(prim == p)[0]), col])))
    bins = collections.Counter(max(int(np.floor(x / 10)) * 10, 0) for x in angles)  # shut (slightly < 0) counts as 0-9
    lo, hi = world_spec(cfg.sim.get("world", "kitchen")).door_deg
    print(f"{len(angles)} play opens in {len(play)} play logs; evaluation resets the door to {lo:.0f}-{hi:.0f} deg")
    for b in sorted(bins):
        print(f"  door at {b:3d}-{b + 9:3d} deg: {bins[b]:3d}")
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    if a.contact:
        _contacts(get, plan, sorted(play), col)
    if not a.retrieved:
        return
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    deg = lambda gt, f: float(np.degrees(np.asarray(gt.arrays["objects"])[int(f), col]))  # noqa: E731
    print("open demos: the door at the demo's first frame, and at each training window's first frame (deg)")
    for lid, o in sorted(plan.out["trainset.hand"].items()):
        seg = get(plan.out["segment"][lid].output)
        if seg.meta.get("task") != "open_microwave":
            continue
        ts = get(o.output)
        ids, li = ts.meta["log_ids"], np.asarray(ts.arrays["log_index"]).astype(int)
        win = np.asarray(ts.arrays["window"]).astype(int)
        starts = sorted(deg(get(plan.out["groundtruth"][ids[i]].output), s) for i, (s, _) in zip(li, win))
        own = deg(get(plan.out["groundtruth"][lid].output), 0) if lid in plan.out["groundtruth"] else float("nan")
        print(f"  demo {lid[:12]} (door {own:.0f}): windows start at {[round(x) for x in starts]}")


def _contacts(get, plan, play_ids, col) -> None:
    import numpy as np

    from diag_touch_point import columns, dlt, proj
    from pipeline.retrieval.labels import task_ids, window_label
    from pipeline.policy.goal import tip_points
    from sim import layout as L
    from sim.world import HANDLE_IN_DOOR_M

    hinge = np.array([*L.DOOR_HINGE_XY, L.MICROWAVE_HALF[2]])

    def handle(theta: float) -> np.ndarray:  # world (3,) m: the door body sits at the hinge, turned by theta about z
        c, s = np.cos(theta), np.sin(theta)
        return hinge + np.array([[c, -s, 0], [s, c, 0], [0, 0, 1]]) @ np.asarray(HANDLE_IN_DOOR_M)

    rows = []  # tip -> handle at contact, -> handle at first frame, -> carrot at first frame (px at 128 px); door deg at both
    for lid in play_ids:
        gt, tc, pa = get(plan.out["groundtruth"][lid].output), get(plan.out["touch"][lid].output), get(plan.out["paths"][lid].output)
        cam = tc.meta.get("camera") or "external"
        key = f"px/{cam}" if f"px/{cam}" in gt.arrays else next(k for k in gt.arrays if k.startswith("px/"))
        P = dlt(np.asarray(gt.arrays["point_xyz"], float), np.asarray(gt.arrays[key], float))
        obj, cols = np.asarray(gt.arrays["objects"], float), columns(gt)
        ids, labels = task_ids(gt), list(gt.meta.get("labels", []))
        tips = tip_points(tc.arrays["xy_px"], tuple(tc.meta["tip_offset_px"]), 128) * 128  # (S, 2) px
        for s, (a, b) in enumerate(np.asarray(pa.arrays["bounds"]).astype(int)):
            if window_label(ids, labels, a, b) != "open_microwave":
                continue
            c = int(np.asarray(tc.arrays["contact"])[s])
            at = lambda xyz: float(np.linalg.norm(proj(P, np.asarray(xyz)[None])[0] - tips[s]))  # noqa: E731
            carrot = obj[a, cols.index("carrot.x"):cols.index("carrot.x") + 3]
            rows.append((at(handle(obj[c, col])), at(handle(obj[a, col])), at(carrot), np.degrees(obj[a, col]),
                         np.degrees(obj[c, col])))
    r = np.asarray(rows)
    print(f"play's open sub-trajectories ({len(r)}): touch's tip point at contact, px at 128 px from")
    for i, what in enumerate(("the handle at the contact frame", "the handle in the first frame", "the carrot in the first frame")):
        print(f"  {what:34s} median {np.median(r[:, i]):5.1f}  (10-90%: {np.percentile(r[:, i], 10):4.1f}-{np.percentile(r[:, i], 90):4.1f})")
    print(f"  the carrot nearer than the first frame's handle in {np.mean(r[:, 2] < r[:, 1]):.0%}")
    print(f"  the door at the first frame median {np.median(r[:, 3]):.0f} deg, at the contact frame {np.median(r[:, 4]):.0f} deg "
          f"(10-90%: {np.percentile(r[:, 4], 10):.0f}-{np.percentile(r[:, 4], 90):.0f})")


if __name__ == "__main__":
    main()
