"""Why the goal cue can miss the object on a grouped task: the touched colour of play's segments, by task.

For every play sub-trajectory whose ground-truth label is a grouped task (scoring only), it reads
the touch stage's tip colour (``tip_colour``: the colour that the goal stage makes the cue of) and
counts, per task, which colour bins it holds, and how often the tracked effector in the segment's
FIRST frame (where touch reads the colour) is already within ``--near`` px of the contact point, so
that the colour read there is the gripper's own (its orange marker blended with the object at JPEG
edges) rather than the object's. Runs (cached) the per-log stages it needs.

    .venv/bin/python experiments/diag_grouped_touch.py [--config configs/affordances.toml] [--store .hand/store]
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--near", type=float, default=8.0, help="px at 128 px")
    a = ap.parse_args()

    import numpy as np

    from pipeline.embedding.objects import N_HUE
    from pipeline.embedding.touch import tip_colour
    from pipeline.project import load_project
    from pipeline.retrieval.index import paths_arrays
    from pipeline.retrieval.labels import task_ids, window_label
    from pipeline.runner import run
    from schemas.artefact import Artefact
    from sim.tasks import GROUPED_TASKS
    from stores import open_store

    cfg = load_project(a.config, ["run.viz=false"])
    st = open_store(a.store)
    plan = run(st, cfg, ["touch", "groundtruth", "track", "paths"], echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    bins: dict[str, Counter] = defaultdict(Counter)
    near: Counter = Counter()
    count: Counter = Counter()
    for lg in plan.logs["play"]:
        lid = lg.log_id
        touch, gt = get(plan.out["touch"][lid].output), get(plan.out["groundtruth"][lid].output)
        track = get(plan.out["track"][lid].output)
        _, _, bounds = paths_arrays(get(plan.out["paths"][lid].output), "diag")
        ids, labels = task_ids(gt), list(gt.meta.get("labels", []))
        xy = np.asarray(track.arrays["xy_px"], np.float32)  # (T, 2) px at the play logs' 128 px
        contact = np.asarray(touch.arrays["xy_px"], np.float32)  # (S, 2) the tracked point at the contact frame
        for s, (b0, b1) in enumerate(bounds):
            lab = window_label(ids, labels, int(b0), int(b1))
            if lab not in GROUPED_TASKS:
                continue
            c = tip_colour(touch.arrays["hist"][s], float(touch.meta["tip_weight"]))
            name = "none" if c is None else ("white" if c == 2 * N_HUE else f"hue{20 * (c // 2)}-{20 * (c // 2) + 20}{'b' if c % 2 else 'd'}")
            bins[lab][name] += 1
            count[lab] += 1
            near[lab] += int(np.linalg.norm(xy[int(b0)] - contact[s]) < a.near)
    print(f"play sub-trajectories per grouped task: tip colour (the goal cue's colour) and first-frame effector "
          f"within {a.near:g} px of the contact point")
    for t in GROUPED_TASKS:
        n = count[t]
        if not n:
            continue
        top = ", ".join(f"{k} {100 * v / n:.0f}%" for k, v in bins[t].most_common(4))
        print(f"  {t:24s} n={n:3d}  effector already there {100 * near[t] / n:3.0f}%   colours: {top}")


if __name__ == "__main__":
    main()
