"""What a demo's top-K holds: the ground-truth label of every retrieved window, per hand demo.

    .venv/bin/python experiments/diag_retrieved_labels.py --config configs/dev.toml --store .hand/store \
        --task close_microwave --condition standard [--no-tip] [--set touch_weight=6]

For each hand demo of ``--task`` in ``--condition`` (standard | shift | ood) it runs the retrieve
stage's code on the artefacts in the store (``experiments/retrieval_eval.py``'s loader) and prints the
labels of the top ``--k`` windows, the query sub-trajectory's own label first. ``--no-tip`` scores
without the touch stage's tip window (its half of the touched histograms is dropped on both sides,
which is what ``tip_weight = 0`` computes). Ground truth is read for scoring only.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import retrieval_eval as RE  # noqa: E402
from pipeline.config import build, parse_set  # noqa: E402
from pipeline.retrieval import labels as L  # noqa: E402
from pipeline.retrieval import methods as M  # noqa: E402
from pipeline.retrieval.scoring import condition, demo_name  # noqa: E402
from pipeline.stages import retrieve as R  # noqa: E402
from pipeline.stages.touch import split  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--task", required=True)
    ap.add_argument("--condition", default="standard", choices=["standard", "shift", "ood"])
    ap.add_argument("--k", type=int, default=25)
    ap.add_argument("--no-tip", action="store_true")
    ap.add_argument("--set", action="append", default=[], dest="sets", help="[stages.retrieve] key=value")
    a = ap.parse_args()
    d = RE.Data(a.config, a.store)
    over = parse_set([f"x.{kv}" for kv in a.sets])["x"] if a.sets else {}
    p = build(R.RetrieveParams, {**d.base, **over, "method": "hand"}, "stages.retrieve")
    touched_of = M.touched_embeddings
    if a.no_tip:
        def _touched(demo, index, live):
            h, s = touched_of(demo, index, live)
            return split(h)[0], split(s)[0]  # the wide windows' parts only
        M.touched_embeddings = _touched
    for lid, (paths, emb, gt, seg) in sorted(d.hand.items()):
        name = demo_name(gt)  # a multi-step demo is named by its subtasks: "cook" matches "slide_pot+..."
        if a.task not in (name, "cook" if "+" in name else None) or condition(gt)[0] != a.condition:
            continue
        ret = R.run(p, {"index": d.index, "parts": d.parts, "paths": paths, "embed": emb, "segment": seg,
                        "gt_play": d.gt_play, "gt_hand": gt, "touch": d.touch.get(lid)})
        h_ids, h_labels = L.task_ids(gt), list(gt.meta.get("labels", []))
        q = [L.window_label(h_ids, h_labels, int(s), int(e)) for s, e in ret.arrays["query_window"]]
        got = []
        for r in range(min(a.k, len(ret.arrays["cost"]))):
            plid = ret.meta["log_ids"][int(ret.arrays["log_index"][r])]
            s, e = ret.arrays["window"][r]
            g = d.gt_play[plid]
            got.append(L.window_label(L.task_ids(g), list(g.meta["labels"]), int(s), int(e)))
        seed = (gt.meta.get("scene") or {}).get("seed", lid[:8])
        print(f"{a.task} {a.condition} demo {seed}: queries {Counter(q).most_common()} -> top {a.k} "
              f"{Counter(got).most_common()}")
    M.touched_embeddings = touched_of


if __name__ == "__main__":
    main()
