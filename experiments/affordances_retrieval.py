"""The affordances world's retrieval, behind the report: how many instances of each behaviour the play
holds, and the ground-truth labels of each method's top-K windows per grouped task (summed over demos).

    .venv/bin/python experiments/affordances_retrieval.py --config configs/affordances.toml --store .hand/aff

Reads the stored retrieve.* and groundtruth outputs of a store that ran
``hand --config configs/affordances.toml run report_retrieval``; ground truth for scoring only.
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import pipeline.runner as R  # noqa: E402
from pipeline.project import load_project  # noqa: E402
from pipeline.retrieval import labels as L  # noqa: E402
from pipeline.retrieval.scoring import condition, demo_name  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/aff")
    ap.add_argument("--k", type=int, default=25)
    ap.add_argument("--methods", default="hand,strap")
    a = ap.parse_args()
    store = open_store(a.store)
    plan = R.status(store, load_project(a.config), ["report_retrieval"])

    def load(oid: str) -> Artefact:
        return Artefact.from_bytes(store.get(oid))

    gt = {lid: load(oc.output) for lid, oc in plan.out["groundtruth"].items() if oc.output}
    inst: Counter = Counter()
    for lid in (lid for lid in gt if plan.by_id[lid].kind == "play"):
        ids, labels = L.task_ids(gt[lid]), gt[lid].meta["labels"]
        starts = [ids[0]] + [b for a_, b in zip(ids[:-1], ids[1:]) if b != a_]
        inst.update(labels[i] for i in starts if i >= 0)
    n_play = sum(plan.by_id[lid].kind == "play" for lid in gt)
    print(f"play instances per behaviour ({n_play} logs): " + ", ".join(f"{t} {n}" for t, n in sorted(inst.items())))
    for m in a.methods.split(","):
        conf: dict = defaultdict(Counter)
        demos: Counter = Counter()
        for lid, oc in plan.out[f"retrieve.{m}"].items():
            if not oc.output or condition(gt[lid])[0] != "standard":
                continue
            ret = load(oc.output)
            task = demo_name(gt[lid], ret)
            demos[task] += 1
            for r in range(min(a.k, len(ret.arrays["cost"]))):
                plid = ret.meta["log_ids"][int(ret.arrays["log_index"][r])]
                w0, w1 = map(int, ret.arrays["window"][r])
                conf[task][L.window_label(L.task_ids(gt[plid]), gt[plid].meta["labels"], w0, w1)] += 1
        print(f"\n{m}: task -> labels of its top {a.k} windows (summed over the standard demos)")
        for t, c in sorted(conf.items()):
            print(f"  {t} ({demos[t]} demos): " + ", ".join(f"{lab} {n}" for lab, n in c.most_common(5)))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
