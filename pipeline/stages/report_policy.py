"""report_policy: successes per method and task, with intervals and paired differences.

JSON:
- ``trials``: {method: {task: rollouts}}, pooled over demos and fine-tune seeds (replicas); base and
  blind (DEMO_FREE) count each distinct evaluation once (by its bytes), not once per demo that asked for it;
- ``success``: {method: {task: successes}}; ``ci95``: {method: {task: [lo, hi]}} Wilson 95% intervals;
- ``paired``: {"hand-base" | "hand-base_vote" | "hand-strap": {task | "all": {"diff": d, "ci95": [lo, hi],
  "trials": n}}}, success-rate differences on shared trial seeds, with a bootstrap over fine-tune seeds
  (replicas) and then trials within each, seeded (the same inputs print the same table). ``base_vote``
  (issue 26) is the base with HAND's voted cue and no adapter, so hand-base_vote is what the fine-tune
  adds over the cue (the Markdown says so in one line); reports from before it have neither;
- ``closest_xy_m``: {method: {task: median}} closest approach of the tool centre (sim state, scoring only);
- ``bases`` (``[run] bases`` > 1): {method: {task: {"rates": {base: [k, n]}, "spread", "worst_gap"}}},
  each pretraining seed's own figure beside the pooled one;
- ``swap`` (the affordances world's task groups): {method: {demonstrated task: {task done: trials,
  "trials": n}}}, the demo-swap confusion from evaluate's ``rival/<task>`` scores; ``paired`` then
  also pools over the grouped tasks (``grouped``);
- ``chain`` (a task of several subtasks: cook, issue 27): {method: {task: {"subtasks": [names in
  order], "prefix": [[k, n]] trials that did the first 1, 2, ... subtasks, "given_previous": [[k, n]]
  each subtask's successes among the trials that did the one before it, with "ci95" Wilson
  intervals; and where the cue had a sequencer, "switch": per subtask but the last, the median of
  (sequencer's switch step - detector's done step) over trials with both, and how many switched
  before the detector fired ("early") or never ("never")}}};
- ``progress``, ``subtasks`` (cook) and ``capped``: evaluations whose policy hit a training time cap.
Markdown table and a PNG bar chart with the intervals.
"""
from __future__ import annotations

import hashlib
import math
import re
from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.stages._plot import png_array, pyplot
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import REPORT

METHODS = ("blind", "base", "base_vote", "hand", "no_vf", "uniform", "scratch", "strap")
LABELS = {"blind": "blind (region centre)", "base": "base", "base_vote": "base + HAND's voted cue", "hand": "HAND", "no_vf": "HAND-VF (no visual filter)",
          "uniform": "HAND-CW (uniform)", "scratch": "HAND (no pretraining)", "strap": "STRAP"}
PAIRS = (("hand", "base"), ("hand", "base_vote"), ("hand", "strap"))
# methods that never see the demo's retrieval: their rollouts depend on the task, the trial seeds and,
# for a base with the goal cue, the demo's goal colour only, so each is counted once per (task, colour)
# however many demos ask for it (one evaluation serves them all), and paired with each demo's own.
# base_vote reads the colour HAND voted for the demo (evaluate.base_vote): the same, per voted colour
DEMO_FREE = ("base", "base_vote", "blind")
Z95 = 1.959964


@dataclass(frozen=True)
class ReportPolicyParams:
    plot: bool = True
    bootstrap: int = 2000  # resamples for the paired-difference intervals
    seed: int = 0  # bootstrap generator seed

    def __post_init__(self):
        check(self.bootstrap >= 100, f"bootstrap must be >= 100 resamples, got {self.bootstrap}")


def wilson(k: int, n: int) -> list[float]:
    """Wilson score 95% interval for k successes of n trials."""
    if n == 0:
        return [0.0, 1.0]
    p, z2 = k / n, Z95 ** 2
    centre = (p + z2 / (2 * n)) / (1 + z2 / n)
    half = Z95 * math.sqrt(p * (1 - p) / n + z2 / (4 * n * n)) / (1 + z2 / n)
    return [round(max(0.0, centre - half), 4), round(min(1.0, centre + half), 4)]


def _records(inputs) -> dict[str, dict[str, list[dict]]]:
    """{method: {task: [one dict per evaluation: replica, demo, seeds, success, progress, ...]}}.
    A DEMO_FREE method's evaluation appears once per distinct artefact (the same work for several
    demos gives the same bytes: blind for every demo of a task, the base for demos of one goal cue),
    with demo None and ``demos`` the demo log ids it serves."""
    out: dict[str, dict[str, list[dict]]] = {}
    seen: dict[tuple, dict] = {}
    for name in sorted(inputs):
        for lid in sorted(inputs[name]):
            ev = inputs[name][lid].require("evaluation")
            node_m = name.removeprefix("evaluate_").split(".")[0]
            # evaluate labels base_vote's rollouts "base" (policy = "base"); its node says which cue it read
            m = node_m if node_m == "base_vote" else (ev.meta.get("method") or node_m)
            s = ev.arrays["success"].astype(bool)
            seeds = ev.arrays["seed"] if "seed" in ev.arrays else np.arange(len(s))
            demo = None if m in DEMO_FREE else (ev.meta.get("demo_log") or lid)
            if demo is None:
                once = (m, hashlib.sha256(ev.to_bytes()).hexdigest())  # what it did, not which demo asked
                if once in seen:
                    seen[once]["demos"].append(lid)
                    continue
            base = re.search(r"\.b(\d+)$", name)  # the pretraining seed's node suffix (dags/graph.py bases)
            rec = {"replica": int(ev.meta.get("replica", 0)), "demo": demo, "demos": [lid], "success": s,
                   "base": int(base.group(1)) if base else 0,
                   "seeds": seeds, "progress": ev.arrays["progress"], "subtasks": ev.meta.get("subtasks", {}),
                   "closest": ev.arrays.get("diag/closest_xy_m"), "capped": bool(ev.meta.get("train_capped", False)),
                   "done_step": {k.removeprefix("diag/done_step/"): v for k, v in ev.arrays.items()
                                 if k.startswith("diag/done_step/")}, "switch_step": ev.arrays.get("switch_step"),
                   "rivals": {k.removeprefix("rival/"): v.astype(bool) for k, v in ev.arrays.items()
                              if k.startswith("rival/")}}
            if demo is None:
                seen[once] = rec
            out.setdefault(m, {}).setdefault(ev.meta["task"], []).append(rec)
    return out


def paired(recs: dict, a: str, b: str, tasks: list[str], n_boot: int, seed: int,
           grouped: list[str] | None = None) -> dict:
    """Success-rate difference a - b per task and pooled ("all"; "grouped": over the task-group tasks,
    where there are some), trials matched by (demo, replica, seed); a DEMO_FREE ``b`` by the evaluation
    that served a's demo (the same rollouts for every demo of one task and goal colour)."""
    rng = np.random.default_rng(seed)
    out, pooled = {}, {}
    pools = {"all": tasks, **({"grouped": grouped} if grouped else {})}
    for t in tasks + list(pools):
        groups: dict[tuple, list[np.ndarray]] = {}
        for task in pools.get(t, [t]):
            eb = {(d, r["replica"]): r for r in recs.get(b, {}).get(task, []) for d in r["demos"]}
            for r in recs.get(a, {}).get(task, []):
                o = eb.get((r["demos"][0], r["replica"]))  # by the demo log the evaluation is filed under
                if o is None or not np.array_equal(o["seeds"], r["seeds"]):
                    continue
                groups.setdefault((task, r["replica"]), []).append(r["success"].astype(float) - o["success"])
        if not groups:
            continue
        by_rep: dict[int, list[np.ndarray]] = {}
        for (task, rep), ds in groups.items():
            by_rep.setdefault(rep, []).extend(ds)
        reps = [np.concatenate(v) for _, v in sorted(by_rep.items())]  # one array of trial diffs per seed
        diff = float(np.concatenate(reps).mean())
        boots = np.empty(n_boot)
        for i in range(n_boot):
            pick = rng.integers(0, len(reps), len(reps))
            boots[i] = np.mean(np.concatenate([reps[j][rng.integers(0, len(reps[j]), len(reps[j]))] for j in pick]))
        (pooled if t in pools else out)[t] = {"diff": round(diff, 4), "trials": int(sum(len(r) for r in reps)),
                                              "seeds": len(reps),
                                              "ci95": [round(float(np.quantile(boots, q)), 4) for q in (0.025, 0.975)]}
    return {**out, **pooled}


def bases(recs: dict) -> dict:
    """{method: {task: {"rates": {base: [successes, trials]}, "spread": max - min rate,
    "worst_gap": the largest |base rate - pooled rate|}}} where a method was evaluated on several
    pretraining seeds (``[run] bases``); empty with one base."""
    out: dict = {}
    for m, by_task in recs.items():
        for t, rs in by_task.items():
            per: dict[int, list[int]] = {}
            for r in rs:
                kn = per.setdefault(r["base"], [0, 0])
                kn[0] += int(r["success"].sum())
                kn[1] += len(r["success"])
            if len(per) < 2:
                continue
            rates = [k / n for k, n in per.values()]
            pooled = sum(k for k, _ in per.values()) / sum(n for _, n in per.values())
            out.setdefault(m, {})[t] = {"rates": {str(b): kn for b, kn in sorted(per.items())},
                                        "spread": round(max(rates) - min(rates), 4),
                                        "worst_gap": round(max(abs(r - pooled) for r in rates), 4)}
    return out


def demo_swap(recs: dict) -> dict:
    """{method: {demonstrated task: {task done: trials, ..., "trials": n}}} for tasks scored with their
    group siblings (evaluate's ``rival/<task>``): which behaviour each method did from the same starts.
    The demonstrated task's own cell is its success count; a good adapter fills the diagonal only."""
    out: dict = {}
    for m, by_task in recs.items():
        for t, rs in by_task.items():
            if not any(r["rivals"] for r in rs):
                continue
            row = {t: sum(int(r["success"].sum()) for r in rs), "trials": sum(len(r["success"]) for r in rs)}
            for r in rs:
                for other, did in r["rivals"].items():
                    row[other] = row.get(other, 0) + int(did.sum())
            out.setdefault(m, {})[t] = row
    return out


def swap_markdown(swap: dict) -> list[str]:
    """One confusion table per task group (tasks scored together): rows (method, demonstrated task),
    columns the group's tasks, cells the % of trials that did each (* marks the demonstrated one)."""
    groups: list[set[str]] = []
    for rows in swap.values():
        for t, row in rows.items():
            tasks = {t} | {c for c in row if c != "trials"}
            hit = [g for g in groups if g & tasks]
            for g in hit:
                groups.remove(g)
                tasks |= g
            groups.append(tasks)
    methods = [m for m in METHODS if m in swap] + sorted(set(swap) - set(METHODS))
    lines = []
    for cols in sorted(sorted(g) for g in groups):
        lines += ["", f"Demo swap, {' / '.join(cols)}: % of trials that did each task, from the same starts", "",
                  "| method | demonstrated | " + " | ".join(cols) + " | trials |", "|" + "---|" * (len(cols) + 3)]
        for m in methods:
            for t in sorted(t for t in swap[m] if t in cols):
                row, n = swap[m][t], swap[m][t]["trials"]
                cells = [f"{100 * row[c] / n:.0f}" + ("*" if c == t else "") if c in row else "-" for c in cols]
                lines.append(f"| {LABELS.get(m, m)} | {t} | " + " | ".join(cells) + f" | {n} |")
    return lines + ([""] if lines else [])


def tables(inputs, p: ReportPolicyParams = ReportPolicyParams()) -> dict:
    recs = _records(inputs)
    if not recs:
        raise StageError("report_policy: no evaluations yet. Fix: add hand demos ([dataset] demo) and run evaluate")
    tasks = sorted({t for d in recs.values() for t in d}, key=lambda t: (t == "cook", t))
    js: dict = {k: {} for k in ("trials", "success", "ci95", "progress", "subtasks", "closest_xy_m")}
    capped = []
    for m, by_task in recs.items():
        for t, rs in by_task.items():
            n, k = sum(len(r["success"]) for r in rs), sum(int(r["success"].sum()) for r in rs)
            js["trials"].setdefault(m, {})[t] = n
            js["success"].setdefault(m, {})[t] = k
            js["ci95"].setdefault(m, {})[t] = wilson(k, n)
            js["progress"].setdefault(m, {})[t] = round(float(np.mean(np.concatenate([r["progress"] for r in rs]))), 4)
            close = [r["closest"] for r in rs if r["closest"] is not None]
            if close:
                js["closest_xy_m"].setdefault(m, {})[t] = round(float(np.median(np.concatenate(close))), 4)
            for r in rs:
                for st, c in r["subtasks"].items():
                    js["subtasks"].setdefault(m, {})[st] = js["subtasks"].get(m, {}).get(st, 0) + int(c)
            if any(r["capped"] for r in rs):
                capped.append(f"{m}/{t}")
    per_base = bases(recs)
    if per_base:
        js["bases"] = per_base
    swap = demo_swap(recs)
    grouped = sorted({t for rows in swap.values() for t in rows})
    js["paired"] = {f"{a}-{b}": paired(recs, a, b, tasks, p.bootstrap, p.seed, grouped) for a, b in PAIRS
                    if a in recs and b in recs}
    if swap:
        js["swap"] = swap
    chains = chain(recs)
    if chains:
        js["chain"] = chains
    js["capped"] = sorted(capped)
    return js


def _subtask_order(task: str, counts: dict[str, int]) -> list[str]:
    """A task's subtasks in order: the sim's list where it names the task, else by count (the tracker
    counts in order, so a later subtask is never done more often)."""
    try:
        from sim.tasks import TASKS
        if task in TASKS and set(TASKS[task].subtasks) == set(counts):
            return list(TASKS[task].subtasks)
    except ImportError:  # a report read outside the simulator's project
        pass
    return sorted(counts, key=lambda st: -counts[st])


def chain(recs: dict) -> dict:
    """Per method and multi-step task: prefix successes, each subtask given the one before, and the
    sequencer's switch step against the detector's done step (module doc, ``chain``)."""
    out: dict = {}
    for m, by_task in recs.items():
        for t, rs in by_task.items():
            counts: dict[str, int] = {}
            for r in rs:
                for st, c in r["subtasks"].items():
                    counts[st] = counts.get(st, 0) + int(c)
            if len(counts) < 2:
                continue
            order = _subtask_order(t, counts)
            n = sum(len(r["success"]) for r in rs)
            prefix = [[counts[st], n] for st in order]
            given = [[counts[st], n if i == 0 else counts[order[i - 1]]] for i, st in enumerate(order)]
            row = {"subtasks": order, "prefix": prefix, "given_previous": given,
                   "ci95": [wilson(k, d) for k, d in given]}
            sw = [r for r in rs if r["switch_step"] is not None and r["done_step"]]
            if sw:
                switch = []
                for i, st in enumerate(order[:-1]):
                    gaps, early, never = [], 0, 0
                    for r in sw:
                        steps = np.asarray(r["switch_step"])
                        at = steps[:, i] if steps.shape[1] > i else np.full(len(steps), -1)
                        done = np.asarray(r["done_step"].get(st, np.full(len(at), -1)))
                        both = (at >= 0) & (done >= 0)
                        gaps += list((at - done)[both])
                        early += int(((at >= 0) & ((done < 0) | (at < done))).sum())
                        never += int((at < 0).sum())
                    switch.append({"median_steps": None if not gaps else float(np.median(gaps)),
                                   "both": len(gaps), "early": early, "never": never})
                row["switch"] = switch
            out.setdefault(m, {})[t] = row
    return out


def chain_markdown(chains: dict) -> list[str]:
    lines = []
    for m, by_task in sorted(chains.items(), key=lambda kv: METHODS.index(kv[0]) if kv[0] in METHODS else 99):
        for t, c in sorted(by_task.items()):
            steps = "; ".join(f"{st} {k}/{d} ({100 * lo:.0f}-{100 * hi:.0f}%)" if d else f"{st} - (never reached)"
                              for st, (k, d), (lo, hi) in zip(c["subtasks"], c["given_previous"], c["ci95"]))
            lines.append(f"- {LABELS.get(m, m)} {t}, each subtask given the one before: {steps}")
            if "switch" in c:
                sw = "; ".join(f"{st} " + ("-" if v["median_steps"] is None else f"{v['median_steps']:+.0f}")
                               + f" (early {v['early']}, never {v['never']})" for st, v in zip(c["subtasks"], c["switch"]))
                lines.append(f"  - sequencer switch minus detector, median steps: {sw}")
    return lines


def markdown(js: dict, methods: list[str], tasks: list[str]) -> str:
    head = "| task | " + " | ".join(LABELS.get(m, m) for m in methods) + " |"
    rows = [head, "|" + "---|" * (len(methods) + 1)]
    for t in tasks:
        cells = []
        for m in methods:
            if t not in js["success"][m]:
                cells.append("-")
                continue
            k, n = js["success"][m][t], js["trials"][m][t]
            lo, hi = js["ci95"][m][t]
            cells.append(f"{k}/{n} ({100 * lo:.0f}-{100 * hi:.0f}%)")
        rows.append(f"| {t} | " + " | ".join(cells) + " |")
    means = [np.mean([js["success"][m][t] / js["trials"][m][t] for t in tasks if t in js["success"][m]]) * 100
             for m in methods]
    rows.append("| **mean %** | " + " | ".join(f"{v:.0f}" for v in means) + " |")
    lines = ["\n".join(rows), ""]
    for pair, d in js.get("paired", {}).items():
        for t, v in d.items():
            lines.append(f"- {pair} on {t}: {100 * v['diff']:+.0f} points (95% bootstrap over {v['seeds']} replica(s), bases × fine-tune seeds: "
                         f"{100 * v['ci95'][0]:+.0f} to {100 * v['ci95'][1]:+.0f}; {v['trials']} paired trials)")
    fine = js.get("paired", {}).get("hand-base_vote", {})
    if fine:  # issue 26: the base arm reads the demo's own colour, so hand-base also credits the vote
        per = ", ".join(f"{t} {100 * v['diff']:+.0f}" for t, v in fine.items() if t not in ("all", "grouped"))
        pooled = f"; pooled {100 * fine['all']['diff']:+.0f}" if "all" in fine else ""
        pooled += f"; pooled over the grouped tasks {100 * fine['grouped']['diff']:+.0f}" if "grouped" in fine else ""
        lines.append(f"- What the fine-tune adds over the voted cue (HAND − base_vote: the same cue "
                     f"and trial seeds, without the adapter): {per}{pooled} points")
    for m, by_task in sorted(js.get("bases", {}).items(), key=lambda kv: METHODS.index(kv[0]) if kv[0] in METHODS else 99):
        per = "; ".join(f"{t} " + "/".join(f"{100 * k / n:.0f}" for k, n in v["rates"].values())
                        + f" (spread {100 * v['spread']:.0f})" for t, v in sorted(by_task.items()))
        lines.append(f"- {LABELS.get(m, m)} per base (% success, base 0/1/...): {per}")
    lines += swap_markdown(js.get("swap", {}))
    lines += chain_markdown(js.get("chain", {}))
    if js.get("capped"):
        lines.append(f"- WARNING: training hit its time cap (not step-reproducible) for {', '.join(js['capped'])}")
    return "\n".join(lines) + "\n"


def bar_png(js: dict, methods: list[str], tasks: list[str]) -> np.ndarray:
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(tasks), 3.2), dpi=100)
    w = 0.8 / len(methods)
    for i, m in enumerate(methods):
        rate = [js["success"][m].get(t, 0) / max(js["trials"][m].get(t, 1), 1) for t in tasks]
        lo = [r - js["ci95"][m].get(t, [0, 0])[0] for r, t in zip(rate, tasks)]
        hi = [js["ci95"][m].get(t, [0, 0])[1] - r for r, t in zip(rate, tasks)]
        ax.bar(np.arange(len(tasks)) + i * w, rate, w, yerr=[lo, hi], capsize=1.5, label=LABELS.get(m, m))
    ax.set_xticks(np.arange(len(tasks)) + 0.4 - w / 2, tasks, fontsize=8)
    ax.set_ylim(0, 1)
    ax.set_ylabel("success rate (Wilson 95%)")
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    return png_array(fig)


def columns(js: dict) -> tuple[list[str], list[str]]:
    """-> (methods in table order, tasks with cook last) of a report's JSON."""
    methods = [m for m in METHODS if m in js["success"]] + sorted(set(js["success"]) - set(METHODS))
    tasks = sorted({t for d in js["success"].values() for t in d}, key=lambda t: (t == "cook", t))
    return methods, tasks


def render(js: dict) -> str:
    """The report's Markdown from its JSON alone (`hand report policy --from FILE.json`). The stored
    JSON's keys are sorted, so the paired differences go back into PAIRS order, tasks (cook last), all."""
    methods, tasks = columns(js)
    names = [f"{a}-{b}" for a, b in PAIRS]
    pairs = {k: js["paired"][k] for k in [*(n for n in names if n in js["paired"]), *sorted(set(js["paired"]) - set(names))]}
    js = {**js, "paired": {k: {t: d[t] for t in [*tasks, "all", "grouped"] if t in d} for k, d in pairs.items()}}
    return markdown(js, methods, tasks)


def run(p: ReportPolicyParams, inputs) -> Artefact:
    js = tables(inputs, p)
    methods, tasks = columns(js)
    arrays = {"png": bar_png(js, methods, tasks)} if p.plot else {}
    return REPORT.artefact(arrays, {"json": js, "markdown": markdown(js, methods, tasks)})


STAGE = STAGES.add(Stage("report_policy", 8, ReportPolicyParams, REPORT, run,
                         doc="policy success per method and task: Wilson intervals, paired differences, JSON/Markdown/PNG"))
