"""Which play windows stand behind a demo's goal vote? Per demo of ``--task``: the voted colour bin,
the vote's weights per bin, and the ground-truth labels and lengths (frames) of the windows its
fine-tune trains on (trainset.hand). For push right's dev demo that votes bin 14 (issue 26,
docs/findings/affordances.md) against one that votes the block's bin 12. With ``--offsets``, per
training window also the play cue (goal's ``target_px`` at the window's first frame) minus the
centroid of ``--bin``'s piece nearest it in that frame, which is where evaluation would put the cue
(px at 128 px): does a bin-14 cue sit elsewhere on the block than bin 12's centroid?

    .venv/bin/python experiments/diag_vote_windows.py [--config configs/affordances.toml] [--store .hand/store] \
        [--task push_green_block_right] [--set KEY=VALUE ...]
"""
from __future__ import annotations

import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def main() -> None:
    from experiments._dev_store import dev_parser

    ap = dev_parser(__doc__, "configs/affordances.toml")
    ap.add_argument("--task", default="push_green_block_right")
    ap.add_argument("--offsets", action="store_true", help="the play cue minus --bin's centroid, per window")
    ap.add_argument("--bin", type=int, default=12, help="with --offsets: the colour bin evaluation locates (12: the green block)")
    a = ap.parse_args()

    import numpy as np

    from experiments._dev_store import gt_label, open_plan
    from schemas.artefact import Artefact

    nodes = ["trainset.hand", "segment", "groundtruth", "goal_vote.hand"] + (["goal", "ingest"] if a.offsets else [])
    cfg, st, plan = open_plan(a.config, a.store, a.set, nodes)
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
        if a.offsets:
            print("  play cue minus bin %d's centroid at each window's first frame, px at 128 px (dx, dy): %s"
                  % (a.bin, _offsets(get, plan, ids, li, win, a.bin)))


def _offsets(get, plan, ids, li, win, colour_bin: int) -> str:
    import numpy as np

    from pipeline.policy.goal import GOAL_KEY, colour_centroid
    from pipeline.stages._frames import frames_of

    out, logs = [], {}  # logs: log id -> (its play cues (T, 2), its goal camera's frames), each read once
    for i, (s, _) in zip(li, win):
        if ids[i] not in logs:
            g = get(plan.out["goal"][ids[i]].output)
            logs[ids[i]] = (np.asarray(g.arrays[GOAL_KEY]),
                            frames_of(get(plan.out["ingest"][ids[i]].output), g.meta.get("camera") or "")[1])
        cues, frames = logs[ids[i]]
        cue = cues[int(s)]  # (2,) (x, y) / size
        c = colour_centroid(frames[int(s)], colour_bin, cue)
        out.append("none" if c is None else "(%+.1f, %+.1f)" % tuple((cue - c) * 128))
    return " ".join(out)


if __name__ == "__main__":
    main()
