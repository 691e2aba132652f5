"""Does the touched object stay where it was? A signal that tells a pick from a tap, where the 2D path cannot.

A tap and a pick share their path (down to the block, then up). They differ in what is left behind:
after a tap the block is still where the effector touched it; after a pick (and a push, or a door
that swung) it is gone from there. Per sub-trajectory this script reads the colour histogram in a
Gaussian window at the touch point (the touch stage's tip point at its contact frame) twice: in the
sub-trajectory's FIRST frame (the touch stage's own reading) and in its LAST frame, and prints the
displacement 1 - cos(first, last) by ground-truth task (scoring only), for play's sub-trajectories
and for the dev demos' and probes' (hand) sub-trajectories: the touch stage's own ``moved`` at
``--sigma``. It also counts, per task, the colour bin that left the tip point most (the touch
stage's ``left``, which ``[stages.goal] colour = "left"`` makes the cue) beside the tip colour (the
default cue's colour): ``left``, the colour that fell most (plain), and ``stayed``, the touch stage's
own ``left``: that colour only where the tip colour itself stayed (``touch.STAY_MAX``).

    .venv/bin/python experiments/diag_displacement.py [--config configs/affordances.toml] [--store .hand/store]
"""
from __future__ import annotations

import argparse
import sys
from collections import defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--sigma", type=float, default=8.0, help="window px at 128 px")
    a = ap.parse_args()

    import numpy as np

    from collections import Counter

    from pipeline.embedding.touch import tip_colour
    from pipeline.project import load_project
    from pipeline.retrieval.index import paths_arrays
    from pipeline.retrieval.labels import task_ids, window_label
    from pipeline.runner import run
    from pipeline.stages._frames import frames_of
    from pipeline.stages.touch import TouchParams, moved, tip_point_colours
    from schemas.artefact import Artefact
    from sim.tasks import GROUPED_TASKS

    cfg = load_project(a.config, ["run.viz=false"])
    from stores import open_store
    st = open_store(a.store)
    plan = run(st, cfg, ["touch", "groundtruth", "track", "paths"], echo=lambda m: None)
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    disp: dict[tuple[str, str], list[float]] = defaultdict(list)
    bins: dict[tuple[str, str, str], Counter] = defaultdict(Counter)
    for role in ("play", "demo", "probe"):
        for lg in plan.logs.get(role, []):
            lid = lg.log_id
            if lid not in plan.out["touch"]:
                continue
            touch, gt = get(plan.out["touch"][lid].output), get(plan.out["groundtruth"][lid].output)
            track = get(plan.out["track"][lid].output)
            ep = get(plan.out["ingest"][lid].output)
            _, frames = frames_of(ep, track.meta.get("camera", ""))
            _, _, bounds = paths_arrays(get(plan.out["paths"][lid].output), "diag")
            xy = np.asarray(track.arrays["xy_px"], np.float32)
            contact = np.asarray(touch.arrays["contact"], np.int64)
            tp = TouchParams(moved_sigma_px=a.sigma, play_tip_offset_px=tuple(touch.meta["tip_offset_px"]),
                             hand_tip_offset_px=tuple(touch.meta["tip_offset_px"]))
            tips = [tip_colour(h, float(touch.meta["tip_weight"])) for h in touch.arrays["hist"]]
            tip_bins = np.array([-1 if c is None else c for c in tips], np.int64)
            mv, stayed = moved(tp, frames, xy, bounds, contact, track.meta.get("kind"), tip_bins)  # the stage's rule
            first, last = tip_point_colours(tp, frames, xy, bounds, contact, track.meta.get("kind"))
            drop = first - last  # (S, D0)
            left = np.where(drop.max(1) >= 0.05, drop.argmax(1), -1)  # plain: the colour that fell most
            side = "hand" if role != "play" else "play"
            ids, labels = task_ids(gt), list(gt.meta.get("labels", []))
            for s, (b0, b1) in enumerate(bounds):
                lab = window_label(ids, labels, int(b0), int(b1))
                if lab not in GROUPED_TASKS:
                    continue
                disp[(side, lab)].append(float(mv[s]))
                bins[(side, lab, "tip")][tip_colour(touch.arrays["hist"][s], float(touch.meta["tip_weight"]))] += 1
                bins[(side, lab, "left")][None if left[s] < 0 else int(left[s])] += 1
                bins[(side, lab, "stayed")]["same" if stayed[s] < 0 else f"{tips[s]}->{int(stayed[s])}"] += 1
    print(f"displacement 1 - cos(first-frame, last-frame colours at the touch point), window {a.sigma:g} px")
    print(f"  {'role':6s} {'task':24s} {'n':>4s} {'p10':>6s} {'p25':>6s} {'median':>6s} {'p75':>6s} {'p90':>6s}")
    for role in ("play", "hand"):
        for t in GROUPED_TASKS:
            v = np.asarray(disp.get((role, t), []))
            if not v.size:
                continue
            q = np.percentile(v, [10, 25, 50, 75, 90])
            print(f"  {role:6s} {t:24s} {v.size:4d} " + " ".join(f"{x:6.3f}" for x in q))
    print("colour bins (objects.colour_bins: 12-15 = the green block's hues, 36 = white; None = no colour): "
          "the tip colour against the colour that left the tip point")
    for role in ("play", "hand"):
        for t in GROUPED_TASKS:
            n = sum(bins[(role, t, "tip")].values())
            if not n:
                continue
            show = lambda c: ", ".join(f"{k} {100 * v / n:.0f}%" for k, v in c.most_common(3))  # noqa: E731
            print(f"  {role:6s} {t:24s} tip: {show(bins[(role, t, 'tip')]):30s} left: {show(bins[(role, t, 'left')]):30s} "
                  f"stayed: {show(bins[(role, t, 'stayed')])}")


if __name__ == "__main__":
    main()
