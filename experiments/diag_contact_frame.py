"""Does a contact-frame term help C_visual? (issue 14: reach_green_block, dev seeds)

The visual filter compares last frames. At the end of a play reach the arm has retreated 8 cm above
the block, so its effector-centred colour histogram holds little of the block it touched, and a
reach to the green block looks like ``touch_block`` on the red one (docs/findings/retrieval.md). This adds a
second term, the squared distance between the two sides' *contact* frames, with weight ``w``:

    C_visual = ||E(hand last) - E(play last)||^2 + w ||E(hand contact) - E(play contact)||^2

Contact frame:
- ``lowimg``: the frame of the window's lowest image point on both sides (y grows down the image);
- ``fk``: on the play side the frame where the tool centre is lowest (forward kinematics of the
  logged joint angles, ``pipeline.policy.kinematics``), on the hand side the lowest image point
  (a hand log has no proprio);
- ``fk_hlast``: the play side's ``fk`` contact frame against the hand's *last* frame (the hand is
  large: its last frame still shows what it touched, where the gripper's does not).

``--replace``: the contact term replaces the last-frame term (w is then irrelevant) instead of
adding to it.

It reuses the first-frame slot of ``visual_costs`` (``first_weight``, 0 in the config) for the
contact term: both sides' "first" embeddings are replaced by the contact frames', so the stage's
own code scores it.

    .venv/bin/python experiments/diag_contact_frame.py --store .hand/store --config configs/dev.toml

Needs the dev retrieval inputs in the store: `hand --config configs/dev.toml run index paths embed
groundtruth segment`. Result in docs/findings/retrieval.md.
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import retrieval_eval as RE  # noqa: E402
from diag_visual_frames import lowest_frame  # noqa: E402
from pipeline.policy.kinematics import EE_KEY, derived  # noqa: E402
from pipeline.retrieval import index as IX  # noqa: E402
from pipeline.runner import status  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402


def play_joint_angles(config: str, store_url: str, log_ids: list[str]) -> dict[str, np.ndarray]:
    """{play log id: (T, J) joint angles} from the ingest artefacts."""
    st = open_store(store_url)
    plan = status(st, RE.load_project(config), ["ingest"])
    out = {}
    for lid in log_ids:
        o = plan.out["ingest"].get(lid)
        if o is None or o.output is None:
            raise SystemExit(f"play log {lid[:8]} has no ingest output; run `hand --config {config} run ingest`")
        out[lid] = np.asarray(Artefact.from_bytes(st.get(o.output)).arrays["joint_pos_rad"])
    return out


def with_contact(d: RE.Data, mode: str, q_by_log: dict[str, np.ndarray] | None, replace: bool = False) -> None:
    """Replace both sides' first-frame embeddings by the contact frames' (in place); ``replace``:
    the last-frame ones instead."""
    IX.forget_open()
    v = IX.open_index(d.index, d.parts)
    lo, _ = v.frame_rows(np.arange(v.n_segments))
    po = v.path_offsets
    rows = []
    for s in range(v.n_segments):
        if mode in ("fk", "fk_hlast"):
            lid = v.log_ids[int(v.log_index[s])]
            a, b = map(int, v.bounds[s])
            z = derived({"joint_pos_rad": q_by_log[lid][a:b]}, EE_KEY)[:, 2]  # (n,) m
            rows.append(int(lo[s]) + int(np.argmin(z)))
        else:
            rows.append(lowest_frame(v.rel_xy[po[s]:po[s + 1]], int(lo[s])))
    if replace:
        v.emb_last = v.frame_emb[np.array(rows)]
    else:
        v.emb_first = v.frame_emb[np.array(rows)]
    for lid, (paths, emb, gt, seg) in list(d.hand.items()):
        e, o = emb.arrays["emb"].copy(), paths.arrays["offsets"]
        for q, (lo_q, hi_q) in enumerate(paths.arrays["bounds"]):
            f = hi_q - 1 if mode == "fk_hlast" else lowest_frame(paths.arrays["rel_xy"][o[q]:o[q + 1]], int(lo_q))
            e[hi_q - 1 if replace else lo_q] = emb.arrays["emb"][f]
        d.hand[lid] = (paths, Artefact(emb.schema, emb.version, {**emb.arrays, "emb": e}, emb.meta), gt, seg)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--mode", nargs="*", default=["lowimg", "fk"], choices=["lowimg", "fk", "fk_hlast"])
    ap.add_argument("--replace", action="store_true", help="the contact term replaces the last-frame term")
    ap.add_argument("--weight", type=float, nargs="*", default=[0.5, 1.0], help="contact-term weights w")
    ap.add_argument("--rerank", type=float, nargs="*", default=[0.35])
    a = ap.parse_args()
    base = RE.Data(a.config, a.store)
    for rr in a.rerank:
        s = RE.summary(RE.evaluate(base, {"rerank": rr}))
        print(json.dumps({"mode": "none", "rerank": rr, **s}), flush=True)
    q_by_log = None
    for mode in a.mode:
        d = RE.Data(a.config, a.store)
        if mode != "lowimg" and q_by_log is None:
            q_by_log = play_joint_angles(a.config, a.store, IX.open_index(d.index, d.parts).log_ids)
        with_contact(d, mode, q_by_log, a.replace)
        for w in ([0.0] if a.replace else a.weight):
            for rr in a.rerank:
                s = RE.summary(RE.evaluate(d, {"rerank": rr, "first_weight": w}))
                print(json.dumps({"mode": mode, "replace": a.replace, "weight": w, "rerank": rr, **s}), flush=True)


if __name__ == "__main__":
    main()
