"""What a camera shift does to a hand path: the least-squares 2D linear map per probe (dev seeds).

    .venv/bin/python experiments/diag_view_maps.py [--config configs/dev.toml] [--seed 1001]

For each task and shift, the ground-truth pixel steps of the unshifted demo (a) and of the same
demo seen from the shifted camera (b) give A = argmin ||b - a A^T|| (b ~ A a). Printed: A, its
singular values, the polar rotation and the relative residual. This is what chose the warp
family of ``pipeline/retrieval/warps.py`` (x squeeze, y scale, vertical shear; little rotation).
Uses ground truth, so it is a diagnostic only; the method never reads it.
"""
from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from pipeline.project import load_project  # noqa: E402
from pipeline.runner import status  # noqa: E402
from schemas.artefact import Artefact  # noqa: E402
from stores import open_store  # noqa: E402

TASKS = ("press_button", "reach_green_block", "close_microwave", "put_lid_on_pot")


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--config", default="configs/dev.toml")
    ap.add_argument("--store", default=".hand/store")
    ap.add_argument("--seed", type=int, default=1001)
    a = ap.parse_args()
    cfg, st = load_project(a.config), open_store(a.store)
    plan = status(st, cfg, ["groundtruth"])
    get = lambda oid: Artefact.from_bytes(st.get(oid))  # noqa: E731
    by_name = {lg.path.name: lg.log_id for r in ("demo", "probe") for lg in plan.logs.get(r, [])}
    px = lambda name: get(plan.out["groundtruth"][by_name[name]].output).arrays["px/external"]  # noqa: E731
    for task in TASKS:
        a_steps = np.diff(px(f"hand_{task}_s{a.seed}.mcap"), axis=0)  # (T-1, 2) px
        for axis in ("yaw", "pitch"):
            for deg in (10, 20, 30):
                b_steps = np.diff(px(f"hand_{task}_{axis}{deg}_s{a.seed}.mcap"), axis=0)
                At, *_ = np.linalg.lstsq(a_steps, b_steps, rcond=None)
                A = At.T
                U, sv, Vt = np.linalg.svd(A)
                rot = np.degrees(np.arctan2((U @ Vt)[1, 0], (U @ Vt)[0, 0]))
                res = np.linalg.norm(b_steps - a_steps @ At) / np.linalg.norm(b_steps)
                print(f"{task:18s} {axis:5s} {deg:2d}: A {np.round(A, 2).tolist()} sv {np.round(sv, 2).tolist()} "
                      f"rot {rot:6.1f} deg, residual {res:.2f}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
