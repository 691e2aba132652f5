"""Does a summary of a segment's last frames beat the last frame as C_visual's cue? (issue 14, reach)

HAND's visual filter compares the last frame's embedding of each play segment with the hand
sub-trajectory's last frame. For reach_green_block the play segments' last frames (the arm 8 cm
above the block after its retreat) carry little green (`objects` histogram), so this replaces
both sides' "last frame" embedding by the mean over the last ``frac`` of the window and scores
retrieval on the dev seeds as `experiments/retrieval_eval.py` does (frac 0 = the stage as it is).

    .venv/bin/python experiments/diag_visual_frames.py --store .hand/store [--frac 0 0.5 1]

Needs the dev retrieval inputs in the store: `hand --config configs/dev.toml run index paths embed
groundtruth segment`. Result (2026-12-15) in docs/findings/retrieval.md: the last frame stays best.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

import retrieval_eval as RE  # noqa: E402
from pipeline.retrieval import index as IX  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402


def tail_mean(emb: np.ndarray, lo: int, hi: int, frac: float) -> np.ndarray:
    """Mean embedding over the last ``frac`` of frames [lo, hi) (at least the last frame)."""
    a = min(int(lo + (hi - lo) * (1 - frac)), hi - 1)
    return emb[a:hi].mean(0)


def lowest_frame(rel: np.ndarray, lo: int) -> int:
    """Frame of a window's lowest image point (max y; y grows down the image): the contact of a
    reach or press seen from above. ``rel``: the window's (n, 2) relative steps, ``lo`` its first frame."""
    if len(rel) == 0:
        return lo
    y = np.concatenate([[0.0], np.cumsum(rel[:, 1])])  # (n+1,) y at frames lo .. lo+n
    return lo + int(np.argmax(y))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--frac", type=float, nargs="*", default=[0.0, 0.5, 1.0],
                    help="fractions of the window to average (0 = the last frame, the stage as it is); "
                         "-1 = the frame of the lowest image point")
    ap.add_argument("--rerank", type=float, nargs="*", default=[0.2, 0.35, 0.7])
    a = ap.parse_args()
    for frac in a.frac:
        d = RE.Data(a.config, a.store)
        IX.forget_open()  # a fresh view: this one is edited below
        v = IX.open_index(d.index, d.parts)  # the view the retrieve stage will reuse (same parts)
        if frac < 0:  # the lowest point's frame on both sides
            lo, _ = v.frame_rows(np.arange(v.n_segments))
            po = v.path_offsets
            v.emb_last = np.stack([v.frame_emb[lowest_frame(v.rel_xy[po[s]:po[s + 1]], int(lo[s]))]
                                   for s in range(v.n_segments)])
            for lid, (paths, emb, gt, seg) in list(d.hand.items()):
                e, o = emb.arrays["emb"].copy(), paths.arrays["offsets"]
                for q, (lo_q, hi_q) in enumerate(paths.arrays["bounds"]):
                    e[hi_q - 1] = emb.arrays["emb"][lowest_frame(paths.arrays["rel_xy"][o[q]:o[q + 1]], int(lo_q))]
                d.hand[lid] = (paths, Artefact(emb.schema, emb.version, {**emb.arrays, "emb": e}, emb.meta), gt, seg)
        elif frac > 0:
            lo, hi = v.frame_rows(np.arange(v.n_segments))
            v.emb_last = np.stack([tail_mean(v.frame_emb, int(l), int(h), frac) for l, h in zip(lo, hi)])
            for lid, (paths, emb, gt, seg) in list(d.hand.items()):
                e = emb.arrays["emb"].copy()
                for lo_q, hi_q in paths.arrays["bounds"]:
                    e[hi_q - 1] = tail_mean(emb.arrays["emb"], int(lo_q), int(hi_q), frac)
                d.hand[lid] = (paths, Artefact(emb.schema, emb.version, {**emb.arrays, "emb": e}, emb.meta), gt, seg)
        for rr in a.rerank:
            s = RE.summary(RE.evaluate(d, {"rerank": rr}))
            print(f"frac {frac:.2f} rerank {rr:.2f}: standard mean {s['std_mean']:.2f} {s['std']}, "
                  f"worst shift {s['shift_min']}, OOD {s['ood']}", flush=True)


if __name__ == "__main__":
    main()
