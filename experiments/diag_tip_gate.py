"""Does the touch stage's tip window cost close, cook and the lid? And does a per-query gate help?
(issue 14; dev seeds)

On test demos the tip window (touch stage, `tip_weight`) raised reach from 13.33 to 20.67 and cost
close (25 -> 21.67), cook (25 -> 20.33) and the lid (24.33 -> 21.33), which the three dev demo seeds
did not show (docs/findings/retrieval.md). This script scores, on the dev seeds of ``--config``, the stored
retrieval settings with the tip part of C_visual's touched-colour term

- ``tip_scale`` s: multiplied by s (0: no tip term; 1: the config);
- ``tip_gate`` g: kept for a query only where its tip colour is found in the play data: the
  ``gate_k``-th smallest tip distance from the query to the play segments, over the largest
  possible one (two different full colours: 2 x tip_weight), is at most g. A hand that touches a
  part of an object the gripper never touches (the microwave's pink handle against its white door)
  finds no match, and its tip term is then noise.

    .venv/bin/python experiments/diag_tip_gate.py --config configs/dev.toml --scale 0 1 --gate 0.3 0.4 0.5 0.6

This patches C_visual's extra terms and ignores the config's own ``tip_gate`` (the product's gate,
methods.tip_gates, also merges a hue's two brightness levels; score it with
``experiments/retrieval_eval.py --set tip_gate=G``). One JSON line per variant (the retrieval_eval
summary); the runs kept are in experiments/diag_tip_gate.out.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
sys.path.insert(0, str(Path(__file__).resolve().parent))

from retrieval_eval import Data, evaluate, summary  # noqa: E402
from pipeline.embedding.objects import merge_brightness  # noqa: E402
from pipeline.retrieval import methods as M  # noqa: E402
from pipeline.stages.touch import split  # noqa: E402

SETTING = {"scale": 1.0, "gate": None, "k": 25, "tip_weight": 4.0}
_orig = M.touched_embeddings


def _patched_extra(p, demo, index, live):
    terms = []
    if p.contact_weight:
        terms.append((p.contact_weight, *M.contact_embeddings(demo, index, live)))
    if p.touch_weight:
        hq, hs = _orig(demo, index, live)
        (wq, tq), (ws, ts) = split(hq), split(hs)
        terms.append((p.touch_weight, wq, ws))
        w = np.full((len(tq), 1), p.touch_weight * SETTING["scale"])
        if SETTING.get("merged") is not None:  # the product's gate (brightness-merged), then the scale
            w = w * M.tip_gates(tq, merge_brightness(ts), SETTING["tip_weight"], SETTING["k"], SETTING["merged"])[:, None]
        elif SETTING["gate"] is not None:  # the unmerged gate
            d = ((tq[:, None, :] - ts[None, :, :]) ** 2).sum(-1)  # (Q, S)
            kth = np.sort(d, axis=1)[:, min(SETTING["k"], d.shape[1]) - 1]
            w[kth / (2 * SETTING["tip_weight"]) > SETTING["gate"], 0] = 0.0
        terms.append((w, tq, ts))
    return terms


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--scale", type=float, nargs="*", default=[0.0, 1.0])
    ap.add_argument("--gate", type=float, nargs="*", default=[])
    ap.add_argument("--gate-k", type=int, default=25)
    ap.add_argument("--merged-gate", type=float, default=None, help="apply the product's gate (methods.tip_gates) "
                    "at this value, then --scale to the tip part of the queries that pass it")
    a = ap.parse_args()
    data = Data(a.config, a.store)
    tw = {float(t.meta["tip_weight"]) for t in data.touch.values() if t is not None}
    if len(tw) != 1:
        raise SystemExit(f"hand touch artefacts disagree on tip_weight: {sorted(tw)}")
    SETTING["tip_weight"], SETTING["k"], SETTING["merged"] = tw.pop(), a.gate_k, a.merged_gate
    M.extra_terms = _patched_extra
    runs = [("scale", s, None) for s in a.scale] + [("gate", 1.0, g) for g in a.gate]
    for kind, s, g in runs:
        SETTING["scale"], SETTING["gate"] = s, g
        t0 = time.perf_counter()
        rep = evaluate(data, {}, ("hand",))
        line = {"config": a.config, "variant": kind, "merged_gate": a.merged_gate, "tip_scale": s, "tip_gate": g, "gate_k": a.gate_k,
                **summary(rep, "hand"), "spread": rep.get("spread", {}).get("hand"),
                "seconds": round(time.perf_counter() - t0, 1)}
        print(json.dumps(line), flush=True)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
