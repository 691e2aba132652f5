"""Does each cook sub-trajectory vote its own object? (issue 27, the per-subtask goal; dev seeds; ground truth for scoring only)

With ``[stages.goal_vote] sequence`` set, every sub-trajectory of a cook demo votes a colour from
its own retrieved windows. For each dev cook demo and each of its sub-trajectories, this prints:
- the hand demo's own tip colour and wide-window colour (stage touch), which the tip gate ranks by;
- the retrieved windows by ground-truth play label (count, and summed retrieval weight);
- the colour each labelled group votes (``goal.segment_colour``, the goal_vote rule) and the winner.

    .venv/bin/python experiments/diag_cook_votes.py --config configs/dev_cook.toml --store .hand/store

Output: experiments/diag_cook_votes.out. The colours play's cue gives each primitive
(experiments/oracle_cook.py PLAY_BINS): slide_pot 0, put_object_in_pot 30 / 33 (the carrot),
put_lid_on_pot 22 (the lid), turn_knob 36 (the knob).
"""
from __future__ import annotations

import argparse
import sys
from collections import Counter, defaultdict
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _dev_store import gt_label, open_plan  # noqa: E402


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--config", default="configs/dev_cook.toml")
    a = ap.parse_args()

    from pipeline.embedding.touch import split, tip_colour
    from pipeline.policy.goal import segment_colour, vote_colour
    from schemas.artefact import Artefact

    _, st, plan = open_plan(a.config, a.store, [], ["retrieve.hand", "groundtruth", "touch", "paths"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    out = lambda node, lid: plan.out[node][lid].output  # noqa: E731
    for lid, oc in sorted(plan.out["retrieve.hand"].items()):
        if oc.output is None:
            raise SystemExit(f"no retrieval for demo {lid[:8]}: run `hand --config {a.config} run retrieve.hand groundtruth`")
        r = get(oc.output)
        ra = r.arrays
        own = get(out("touch", lid))
        hist, tw = np.asarray(own.arrays["hist"]), float(own.meta["tip_weight"])
        bounds = np.asarray(get(out("paths", lid)).arrays["bounds"]).tolist()
        print(f"# demo {lid[:8]}: sub-trajectories {bounds}; own tip colours {[tip_colour(h, tw) for h in hist]}, "
              f"wide {[int(np.argmax(split(h)[0])) for h in hist]}")
        touches, paths = {}, {}
        for q in range(len(ra["query_window"])):
            labels, weights, votes = Counter(), Counter(), defaultdict(Counter)
            for j in np.nonzero(ra["query"] == q)[0]:
                pl = r.meta["log_ids"][int(ra["log_index"][j])]
                if pl not in touches:
                    touches[pl], paths[pl] = get(out("touch", pl)), get(out("paths", pl))
                s, e = (int(v) for v in ra["window"][j])
                name = gt_label(get(out("groundtruth", pl)), s, e) or "pause"
                w = float(ra["weight"][j])
                labels[name] += 1
                weights[name] += w
                pb = np.asarray(paths[pl].arrays["bounds"])
                seg = np.nonzero((pb[:, 0] <= s) & (s < pb[:, 1]))[0]
                tc = touches[pl]
                c = segment_colour(np.asarray(tc.arrays["hist"])[int(seg[0])], float(tc.meta["tip_weight"])) if len(seg) else None
                votes[name][c] += w
            win, _, _ = vote_colour(r, touches, paths, query=q)
            print(f"  sub-trajectory {q}: windows {dict(labels.most_common())}; weight "
                  f"{ {k: round(v, 1) for k, v in weights.most_common(3)} }; votes by label "
                  f"{ {k: {str(c): round(v, 1) for c, v in cv.items()} for k, cv in votes.items()} }; winner {win}")


if __name__ == "__main__":
    main()
