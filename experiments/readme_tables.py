"""Print the README's tracking, retrieval and policy tables from `hand report ... --json` output files.

    .venv/bin/hand --config configs/demo.toml report tracking && .venv/bin/hand --config configs/demo.toml report retrieval
    .venv/bin/python experiments/readme_tables.py reports/tracking.json reports/retrieval.json
    .venv/bin/python experiments/readme_tables.py docs/results/benchmark_policy.json   # `make benchmark`'s policy JSON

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


POLICY = {"blind": "blind", "base": "base", "base_vote": "base + voted cue", "hand": "HAND", "no_vf": "HAND-VF",
          "uniform": "HAND-CW", "scratch": "HAND, no pretraining", "strap": "STRAP"}


def policy(rep: dict) -> None:
    """Successes / trials (Wilson 95%) per task and method, the mean, and the paired differences."""
    methods = [m for m in POLICY if m in rep["success"]]
    tasks = sorted({t for m in methods for t in rep["success"][m]})
    print("| task | " + " | ".join(POLICY[m] for m in methods) + " |")
    print("|---" * (len(methods) + 1) + "|")
    for t in tasks:
        cells = []
        for m in methods:
            k, n, (lo, hi) = rep["success"][m][t], rep["trials"][m][t], rep["ci95"][m][t]
            cells.append(f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f}%)")
        print(f"| {t} | " + " | ".join(cells) + " |")
    means = [100 * sum(rep["success"][m][t] / rep["trials"][m][t] for t in tasks) / len(tasks) for m in methods]
    print("| **mean %** | " + " | ".join(f"{v:.0f}" for v in means) + " |")
    for pair, by_task in rep.get("paired", {}).items():
        a, b = pair.split("-")
        parts = [f"{t} {100 * d['diff']:+.0f} ({100 * d['ci95'][0]:+.0f} to {100 * d['ci95'][1]:+.0f})"
                 for t, d in by_task.items() if t != "all"]
        pooled = by_task.get("all")
        print(f"- {POLICY[a]} − {POLICY[b]}: " + ", ".join(parts)
              + (f"; pooled {100 * pooled['diff']:+.0f} ({100 * pooled['ci95'][0]:+.0f} to {100 * pooled['ci95'][1]:+.0f})"
                 if pooled else ""))


def main() -> int:
    for path in sys.argv[1:]:
        rep = json.load(open(path))
        (retrieval if "precision" in rep else policy if "success" in rep else tracking)(rep)
        print()
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
