"""Would "the colour that arrived at the tip point" name a pick-and-place's object? (issue 27; dev seeds; ground truth for scoring only)

The carrot's sub-trajectory votes the lid's colour (experiments/diag_cook_votes.py): its tip point
is where the carrot is put down. Stage touch reads the colours at that point in the sub-trajectory's
first and last frames (``tip_point_colours``). ``left`` is the colour that fell there, and this asks
about the colour that rose: the object brought to the point. The rule mirrors ``left``: the bin
with the largest rise that holds at least LEFT_SHARE of the last frame's window and rose by at least
LEFT_MIN, else -1. It prints the rule's bin for each dev cook demo's sub-trajectories, and its
counts over the play logs' cook primitives by ground-truth label. The carrot's bins are 30-33, the
lid's 22.

    .venv/bin/python experiments/diag_cook_arrived.py --config configs/dev_cook.toml --store .hand/store

Output: experiments/diag_cook_arrived.out.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _dev_store import gt_label, open_plan  # noqa: E402

COOK = ("slide_pot", "put_object_in_pot", "put_lid_on_pot", "turn_knob")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--config", default="configs/dev_cook.toml")
    a = ap.parse_args()

    from pipeline.retrieval.index import paths_arrays
    from pipeline.stages import touch as T
    from pipeline.stages._frames import frames_of
    from schemas.artefact import Artefact

    cfg, st, plan = open_plan(a.config, a.store, [], ["ingest", "track", "paths", "touch", "groundtruth", "demo_task"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    p = T.TouchParams(**{k: v for k, v in cfg.stage_params("touch").items() if k in T.TouchParams.__dataclass_fields__})

    def arrived(lid):
        tr, tc = get(plan.out["track"][lid].output), get(plan.out["touch"][lid].output)
        _, _, bounds = paths_arrays(get(plan.out["paths"][lid].output), "diag")
        _, frames = frames_of(get(plan.out["ingest"][lid].output), tr.meta.get("camera", ""))
        first, last = T.tip_point_colours(p, frames, np.asarray(tr.arrays["xy_px"], np.float32), bounds,
                                          np.asarray(tc.arrays["contact"]), tr.meta.get("kind"))
        rise = last - first
        out = []
        for s in range(len(first)):
            j = int(np.argmax(np.where(last[s] >= T.LEFT_SHARE, rise[s], -1.0)))
            out.append(j if rise[s, j] >= T.LEFT_MIN else -1)
        return out, bounds

    demos = sorted(plan.out["demo_task"])
    for lid in demos:
        print(f"hand demo {lid[:8]}: arrived per sub-trajectory {arrived(lid)[0]}")
    counts: dict[str, Counter] = {}
    for lid in sorted(set(plan.out["touch"]) - set(demos)):
        arr, bounds = arrived(lid)
        gt = get(plan.out["groundtruth"][lid].output)
        for s, (b0, b1) in enumerate(bounds):
            name = gt_label(gt, int(b0), int(b1))
            if name in COOK:
                counts.setdefault(name, Counter())[arr[s]] += 1
    for name in COOK:
        print(f"play {name}: arrived bin (count) {counts.get(name, Counter()).most_common(5)}")


if __name__ == "__main__":
    main()
