"""Which play windows stand behind a demo's goal vote? Per demo of ``--task``: the voted colour bin,
the vote's weights per bin, and the ground-truth labels and lengths (frames) of the windows its
fine-tune trains on (trainset.hand). For push right's dev demo that votes bin 14 (issue 26,
docs/findings/affordances.md) against one that votes the block's bin 12.

    .venv/bin/python experiments/diag_vote_windows.py [--config configs/affordances.toml] [--store .hand/store] \
        [--task push_green_block_right] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    from experiments._dev_store import add_set_flag

    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/affordances.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--task", default="push_green_block_right")
    add_set_flag(ap)
    a = ap.parse_args()

    import numpy as np

    from experiments._dev_store import gt_label, open_plan
    from schemas.artefact import Artefact

    cfg, st, plan = open_plan(a.config, a.store, a.set, ["trainset.hand", "segment", "groundtruth", "goal_vote.hand"])
    get = lambda key: Artefact.from_bytes(st.get(key))  # noqa: E731
    for lid, o in sorted(plan.out["trainset.hand"].items()):
        if get(plan.out["segment"][lid].output).meta.get("task") != a.task:
            continue
        ts, gv = get(o.output), get(plan.out["goal_vote.hand"][lid].output)
        ids, li, win = ts.meta["log_ids"], np.asarray(ts.arrays["log_index"]).astype(int), np.asarray(ts.arrays["window"])
        labels = [gt_label(get(plan.out["groundtruth"][ids[i]].output), int(s), int(e)) for i, (s, e) in zip(li, win)]
        votes = {k: round(v, 1) for k, v in sorted(gv.meta.get("votes", {}).items(), key=lambda kv: -kv[1])}
        print(f"demo {lid[:12]}: voted bin {gv.meta['colour_bin']}, weights {votes}")
        print(f"  its {len(labels)} training windows: {sum(lab == a.task for lab in labels)} labelled {a.task}, "
              f"others {sorted({str(lab) for lab in labels if lab != a.task}) or '-'}; lengths {(win[:, 1] - win[:, 0]).tolist()}")


if __name__ == "__main__":
    main()
