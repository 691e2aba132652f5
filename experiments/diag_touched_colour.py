"""Does "the colour of what the effector touched" tell reach_green_block from touch_block? (issue 14, dev)

The effector-centred histograms of the last and the contact frame see the block *under* the gripper
or hand, which covers it. This cue looks at the same image point before the effector got there:

    touched(sub-trajectory) = colour histogram, Gaussian window of ``--sigma`` px (at 128 px), around
                              the effector's image position at the contact frame (lowest image point),
                              read in the sub-trajectory's FIRST frame (the effector elsewhere),
                              then the same in a narrow window (``--tip-sigma``) at the effector's
                              tip, weighted by ``--tip-weight`` (the touch stage's ``features``)

and scores it as the retrieve stage's ``touch_weight`` term, ``w * ||touched(hand) - touched(play)||^2``.
Images and tracks only, both sides alike; the camera may have moved between play and demo, since
each side reads its own frames. Scored through the retrieve stage's own code.

    .venv/bin/python experiments/diag_touched_colour.py --store .hand/store --config configs/dev.toml

Needs the dev retrieval inputs in the store (`hand --config configs/dev.toml run ingest track index
paths embed groundtruth segment`). Result in docs/findings/retrieval.md.
"""
from __future__ import annotations

import argparse
import json
import sys
from dataclasses import replace
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import retrieval_eval as RE  # noqa: E402
from pipeline.embedding.objects import touched_histograms  # noqa: E402
from pipeline.retrieval import index as IX  # noqa: E402
from pipeline.retrieval import methods as M  # noqa: E402
from pipeline.retrieval.visual import contact_frames  # noqa: E402
from pipeline.runner import status  # noqa: E402
from pipeline.stages import touch  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402

FRAMES = "frames/external"  # the tracking camera of the sim's logs (the stages' default camera)


def touched(frames: np.ndarray, xy: np.ndarray, rel: np.ndarray, off: np.ndarray, bounds: np.ndarray,
            kind: str, p: touch.TouchParams, skip: float = 0.0, tip_nearest: bool = False) -> np.ndarray:
    """(S, D) the touch stage's features of every sub-trajectory (``p``, contact frames at ``skip``).
    ``tip_nearest``: the tip window describes the object colour nearest the tip where it holds
    almost none (``window_histogram(nearest=True)``; measured, not a stage option)."""
    contact = contact_frames(rel, off, bounds[:, 0], skip)
    if not (tip_nearest and p.tip_weight):
        return touch.features(p, frames, xy, bounds[:, 0], contact, kind)
    wide = touch.features(replace(p, tip_weight=0.0), frames, xy, bounds[:, 0], contact, kind)
    tip = touched_histograms(frames, xy, bounds[:, 0], contact, p.tip_sigma_px, p.tip_offset_px(kind), nearest=True)
    return np.concatenate([wide, np.float32(np.sqrt(p.tip_weight)) * tip], axis=1)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--sigma", type=float, nargs="*", default=[10.0], help="the wide window (touch.sigma_px)")
    ap.add_argument("--tip-sigma", type=float, nargs="*", default=[1.75], help="touch.tip_sigma_px")
    ap.add_argument("--tip-weight", type=float, nargs="*", default=[4.0], help="touch.tip_weight (0: no tip window)")
    ap.add_argument("--tip-nearest", type=int, nargs="*", default=[0],
                    help="1: a tip window with almost no object colour describes the nearest one (not a stage option)")
    ap.add_argument("--play-tip-offset", default=None, help="dx,dy: touch.play_tip_offset_px (default: the stage's)")
    ap.add_argument("--hand-tip-offset", default=None, help="dx,dy: touch.hand_tip_offset_px")
    ap.add_argument("--weight", type=float, nargs="*", default=[8.0], help="retrieve.touch_weight")
    ap.add_argument("--rerank", type=float, nargs="*", default=[0.35])
    ap.add_argument("--skip", type=float, nargs="*", default=[0.5],
                    help="contact frame: the lowest image point after this fraction of the sub-trajectory "
                         "(for the contact-frame term too)")
    a = ap.parse_args()
    offsets = {f"{k}_tip_offset_px": tuple(map(float, v.split(","))) for k, v in
               (("play", a.play_tip_offset), ("hand", a.hand_tip_offset)) if v}
    d = RE.Data(a.config, a.store)
    st = open_store(a.store)
    plan = status(st, RE.load_project(a.config), ["ingest", "track", "paths"])
    get = lambda node, lid: Artefact.from_bytes(st.get(plan.out[node][lid].output))  # noqa: E731
    view = IX.open_index(d.index, d.parts)
    play_inputs, hand_inputs = {}, {}
    for lid in view.log_ids:
        p = get("paths", lid)
        tr = get("track", lid)
        play_inputs[lid] = (get("ingest", lid).arrays[FRAMES], tr.arrays["xy_px"],
                            p.arrays["rel_xy"], p.arrays["offsets"], p.arrays["bounds"], tr.meta.get("kind"))
    for lid, (paths, *_rest) in d.hand.items():
        tr = get("track", lid)
        hand_inputs[lid] = (get("ingest", lid).arrays[FRAMES], tr.arrays["xy_px"],
                            paths.arrays["rel_xy"], paths.arrays["offsets"], paths.arrays["bounds"], tr.meta.get("kind"))
    print(f"loaded {len(play_inputs)} play and {len(hand_inputs)} hand logs", file=sys.stderr, flush=True)
    base = RE.summary(RE.evaluate(d, {}))
    print(json.dumps({"touched": None, **base}), flush=True)
    of, touched_of = M.Demo.of, M.touched_embeddings
    emb_contact = view.emb_contact
    grid = [(k, s, ts, tw, tn) for k in a.skip for s in a.sigma for ts in a.tip_sigma for tw in a.tip_weight
            for tn in a.tip_nearest]
    for skip, sigma, tip_sigma, tip_weight, tip_nearest in grid:
        tp = touch.TouchParams(sigma_px=sigma, tip_sigma_px=tip_sigma, tip_weight=tip_weight, **offsets)
        tn = bool(tip_nearest)
        p_t = np.concatenate([touched(*play_inputs[lid], tp, skip, tn) for lid in view.log_ids])  # (S, D) index order
        h_t = {id(d.hand[lid][0]): touched(*hand_inputs[lid], tp, skip, tn) for lid in d.hand}  # paths -> (Q, D)
        h_c = {id(d.hand[lid][0]): contact_frames(*hand_inputs[lid][2:4], hand_inputs[lid][4][:, 0], skip)
               for lid in d.hand}
        view.emb_contact = view.frame_emb[
            view.frame_offsets[view.log_index] + contact_frames(view.rel_xy, view.path_offsets, view.bounds[:, 0], skip)]

        def demo_of(paths, embed, touch=None):
            demo = of(paths, embed)
            demo.touched, demo.contact = h_t[id(paths)], h_c[id(paths)]
            return demo

        # the stage's own touched-colour term, fed with this skip's and sigma's histograms
        M.Demo.of, M.touched_embeddings = staticmethod(demo_of), lambda demo, index, live: (demo.touched[live], p_t)
        try:
            for w in a.weight:
                for rr in a.rerank:
                    s = RE.summary(RE.evaluate(d, {"rerank": rr, "touch_weight": w}))
                    print(json.dumps({"touched": {"sigma": sigma, "weight": w, "rerank": rr, "skip": skip,
                                                  "tip_sigma": tip_sigma, "tip_weight": tip_weight,
                                                  "tip_nearest": bool(tip_nearest),
                                                  "tip_offsets": [tp.play_tip_offset_px, tp.hand_tip_offset_px]},
                                      **s}),
                          flush=True)
        finally:
            M.Demo.of, M.touched_embeddings = of, touched_of
    view.emb_contact = emb_contact


if __name__ == "__main__":
    main()
