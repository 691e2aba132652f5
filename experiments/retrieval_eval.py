"""Retrieval experiments in process: score retrieve-param variants on the artefacts a run left.

    .venv/bin/hand --config configs/dev.toml run index paths embed groundtruth   # once
    .venv/bin/python experiments/retrieval_eval.py --config configs/dev.toml --variant paper --variant warps

Loads the index, every hand log's paths and embeddings and the ground truth from the store (no
stage re-runs), runs ``pipeline.retrieval.methods`` with each variant's params exactly as the
``retrieve`` stage does, and scores it with ``pipeline.retrieval.scoring`` (the report's rules).
Variants are named sets of ``[stages.retrieve]`` overrides on top of the config (``VARIANTS``);
``--set key=value`` adds ad hoc ones. Tune with configs/dev.toml (dev demo seeds, the dev OOD
scene); configs/demo.toml (test seeds) is for the final figures only.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.config import build, parse_set  # noqa: E402
from pipeline.project import load_project  # noqa: E402
from pipeline.retrieval.scoring import score  # noqa: E402
from pipeline.runner import DATASET, status  # noqa: E402
from pipeline.stages import retrieve as R  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402

WARPS = {"warp_x_scale": [0.35, 0.6, 1.0], "warp_y_scale": [0.6, 1.0, 1.5], "warp_shear": [-0.6, -0.3, 0.0, 0.3, 0.6]}
VARIANTS = {
    "paper": {"first_weight": 1.0, "resample_step": 0.0, "m": 100, "rerank": 0.0, "warp_y_scale": [], "warp_penalty": 0.0,
              "contact_weight": 0.0, "touch_weight": 0.0},
    "old_config": {"m": 100, "rerank": 0.0, "warp_y_scale": [], "warp_penalty": 0.0, "contact_weight": 0.0,
                   "touch_weight": 0.0},  # demo.toml before issue 14
    "no_contact": {"contact_weight": 0.0, "touch_weight": 0.0},  # the config before the contact-frame terms
    "no_touch": {"touch_weight": 0.0},
    "config": {},
    "no_resample": {"resample_step": 0.0},
    "warps": {**WARPS, "warp_penalty": 0.1},
    "warps_p0": {**WARPS, "warp_penalty": 0.0},
    "warps_p03": {**WARPS, "warp_penalty": 0.3},
    "fallback": {"vf_min_gap": 0.2},
}


class Data:
    def __init__(self, config: str, store_url: str):
        cfg = load_project(config)
        self.cfg, st = cfg, open_store(store_url)
        plan = status(st, cfg, ["index", "paths", "embed", "groundtruth", "segment", "touch"])
        get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
        self.index = get(plan.out["index"][DATASET].output)
        self.parts = {lid: get(oid) for lid, oid in self.index.meta["parts"].items()}
        hand = sorted(lg.log_id for r in ("demo", "probe") for lg in plan.logs.get(r, []))
        play = sorted(lg.log_id for lg in plan.logs.get("play", []))
        out = lambda node, lid: plan.out[node].get(lid)  # noqa: E731
        missing = [lid for lid in hand if not (out("paths", lid) and out("paths", lid).output)]
        if missing:
            raise SystemExit(f"{len(missing)} hand logs lack paths; run `hand --config {config} run paths embed "
                             f"groundtruth index` first")
        self.hand = {lid: (get(out("paths", lid).output), get(out("embed", lid).output),
                           get(out("groundtruth", lid).output), get(out("segment", lid).output)) for lid in hand}
        self.gt_play = {lid: get(out("groundtruth", lid).output) for lid in play if out("groundtruth", lid).output}
        # the touch stage's artefacts (None where it has not run: then touch_weight must be 0)
        self.touch = {lid: get(o.output) if (o := out("touch", lid)) and o.output else None for lid in hand}
        self.base = cfg.stage_params("retrieve")


def evaluate(data: Data, overrides: dict, methods=("hand",)) -> dict:
    retrieved = {}
    for m in methods:
        p = build(R.RetrieveParams, {**data.base, **overrides, "method": m},
                  "stages.retrieve")
        per = {}
        for lid, (paths, emb, gt, seg) in data.hand.items():
            inputs = {"index": data.index, "parts": data.parts, "paths": paths, "embed": emb, "segment": seg, "gt_play": data.gt_play,
                      "gt_hand": gt, "touch": data.touch.get(lid)}
            per[lid] = R.run(p, inputs)
        retrieved["no_vf" if m == "hand_no_vf" else m] = per
    return score(retrieved, data.gt_play, {lid: v[2] for lid, v in data.hand.items()}, 25)


def summary(rep: dict, method: str = "hand") -> dict:
    prec = rep["precision"].get(method, {})
    shift = rep["camera_shift"].get(method, {})
    ood = rep["ood"].get(method, {})
    return {"std_mean": round(float(np.mean(list(prec.values()))), 2), "std": prec,
            "std_min": min(prec.values()), "shift": shift,
            "shift_min": min(v for ax in shift.values() for v in ax.values()) if shift else None,
            "ood": ood, "ood_min": min(ood.values()) if ood else None,
            "cook_f1": rep["hand_boundary_f1"].get("cook", {}).get("f1")}


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--variant", action="append", default=[], help=f"one of {sorted(VARIANTS)} (repeatable)")
    ap.add_argument("--set", action="append", default=[], dest="sets", help="an ad hoc variant: key=value[;key=value]")
    ap.add_argument("--method", default="hand", help="hand | hand_no_vf | strap | random")
    ap.add_argument("--out", help="append one JSON line per variant to this file")
    a = ap.parse_args()
    data = Data(a.config, a.store)
    runs = [(v, VARIANTS[v]) for v in a.variant or ["config"]]
    runs += [(s, parse_set([f"x.{kv}" for kv in s.split(";")])["x"]) for s in a.sets]
    for name, over in runs:
        t0 = time.perf_counter()
        rep = evaluate(data, over, (a.method,))
        s = summary(rep, "no_vf" if a.method == "hand_no_vf" else a.method)
        line = {"config": a.config, "variant": name, "overrides": over, "method": a.method, **s,
                "seconds": round(time.perf_counter() - t0, 1)}
        print(json.dumps(line), flush=True)
        if a.out:
            with open(a.out, "a") as f:
                f.write(json.dumps(line) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
