"""Print the README's tracking and retrieval tables from `hand report ... --json` output files.

    .venv/bin/hand --config configs/demo.toml report tracking && .venv/bin/hand --config configs/demo.toml report retrieval
    .venv/bin/python bench/readme_tables.py reports/tracking.json reports/retrieval.json

Cells are "mean ± std" over the demo seeds (the report's ``spread``); goals say met or missed
with the number reached (the report's ``goals``).
"""
from __future__ import annotations

import json
import sys

NAMES = {"hand": "HAND", "no_vf": "HAND-VF", "strap": "STRAP", "random": "random", "oracle": "oracle"}


def ordered(d: dict) -> list:
    return sorted(d.items(), key=lambda kv: list(NAMES).index(kv[0]) if kv[0] in NAMES else len(NAMES))


def cell(s: dict) -> str:
    return f"{s['mean']:g} ± {s['std']:g}" if s["n"] > 1 else f"{s['mean']:g}"


def tracking(rep: dict) -> None:
    print("| log kind | logs | median px | within 3 px | boundary F1 | goal (median <= 1 px, >= 95% within 3 px) |")
    print("|---|---|---|---|---|---|")
    for k, r in sorted(rep["per_kind"].items(), key=lambda kv: ("play", "hand", "hand_shifted", "hand_ood").index(kv[0])):
        if r["n_logs"]:
            met = r["median_px"] <= 1.0 and r["within_3px"] >= 0.95
            f1 = "-" if r["boundary_f1"] is None else r["boundary_f1"]
            print(f"| {k} | {r['n_logs']} | {r['median_px']} | {100 * r['within_3px']:.1f}% | {f1} | {'met' if met else 'missed'} |")


def retrieval(rep: dict) -> None:
    sp = rep["spread"]
    tasks = sorted({t for d in rep["precision"].values() for t in d})
    print("| method | " + " | ".join(tasks) + " | mean |")
    print("|---" * (len(tasks) + 2) + "|")
    for m, d in ordered(sp["precision"]):
        mean = sum(rep["precision"][m].values()) / len(rep["precision"][m])
        print(f"| {NAMES.get(m, m)} | " + " | ".join(cell(d[t]) if t in d else "-" for t in tasks) + f" | {mean:.1f} |")
    print()
    cols = [(a, g) for a in ("yaw", "pitch") for g in ("10", "20", "30")]
    print("| method | " + " | ".join(f"{a} {g}°" for a, g in cols) + " |")
    print("|---" * (len(cols) + 1) + "|")
    for m, d in ordered(sp["camera_shift"]):
        print(f"| {NAMES.get(m, m)} | " + " | ".join(cell(d[a][g]) if g in d.get(a, {}) else "-" for a, g in cols) + " |")
    print()
    ot = sorted({t for d in rep["ood"].values() for t in d})
    print("| method (test OOD scene) | " + " | ".join(ot) + " |")
    print("|---" * (len(ot) + 1) + "|")
    for m, d in ordered(sp["ood"]):
        print(f"| {NAMES.get(m, m)} | " + " | ".join(cell(d[t]) if t in d else "-" for t in ot) + " |")
    print()
    for g, v in rep["goals"].items():
        print(f"- {g}: {'met' if v['met'] else 'missed'} ({v['reached']}, goal {v['need']})")
    for t, v in rep["hand_boundary_f1"].items():
        print(f"- hand boundary F1, {t}: {v['f1']} (per demo {v['per_demo']}, ±{v['tol_steps']} frames)")


def main() -> int:
    for path in sys.argv[1:]:
        rep = json.load(open(path))
        (retrieval if "precision" in rep else tracking)(rep)
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
