"""From which door angles does play open the microwave? (issue 26: open fails where the door starts at
25-34 degrees, experiments/diag_grouped_rollout.out section open_microwave).

    .venv/bin/python experiments/diag_play_door.py [--config configs/affordances.toml] [--store .hand/store]

Counts play's open_microwave primitives by the door's angle in each one's first frame (ground truth's
``objects``, whose last columns are sim.world.FIXTURE_JOINTS), in 10-degree bins, beside the range
evaluation resets the door to (the world's ``door_deg``). With ``--retrieved``, also the door's angle in
the first frame of each window an open demo's fine-tune trains on (trainset.hand), beside the demo's own.
"""
from __future__ import annotations

import argparse
import collections
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    from experiments._dev_store import add_set_flag

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--retrieved", action="store_true", help="also the door angles of the open demos' training windows")
    add_set_flag(ap)
    a = ap.parse_args()

    import numpy as np

    from experiments._dev_store import open_plan
    from schemas.artefact import Artefact
    from sim.world import FIXTURE_JOINTS
    from sim.worlds import world_spec

    nodes = ["groundtruth", "segment", "trainset.hand"] if a.retrieved else ["groundtruth"]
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


if __name__ == "__main__":
    main()
