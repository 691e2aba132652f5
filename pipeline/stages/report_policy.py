"""report_policy: successes per method and task, side by side, from every evaluation.

JSON: {"trials": n, "success": {method: {task: successes}}, "progress": {method: {task: mean}},
"subtasks": {method: {subtask: successes}} (cook)}; a Markdown table; a PNG bar chart.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import StageError
from pipeline.stages._plot import png_array, pyplot
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import REPORT

METHODS = ("base", "hand", "no_vf", "uniform", "scratch", "strap")
LABELS = {"base": "base", "hand": "HAND", "no_vf": "HAND-VF (no visual filter)", "uniform": "HAND-CW (uniform)",
          "scratch": "HAND (no pretraining)", "strap": "STRAP"}


@dataclass(frozen=True)
class ReportPolicyParams:
    plot: bool = True


def tables(inputs) -> tuple[int, dict, dict, dict]:
    trials: set[int] = set()
    success: dict[str, dict[str, int]] = {}
    progress: dict[str, dict[str, float]] = {}
    subtasks: dict[str, dict[str, int]] = {}
    for name in sorted(inputs):
        method = name.removeprefix("evaluate_")
        for lid in sorted(inputs[name]):
            ev = inputs[name][lid].require("evaluation")
            task = ev.meta["task"]
            n = int(len(ev.arrays["success"]))
            trials.add(n)
            success.setdefault(method, {})[task] = success.get(method, {}).get(task, 0) + int(ev.arrays["success"].sum())
            progress.setdefault(method, {}).setdefault(task, []).append(float(ev.arrays["progress"].mean()))
            for st, k in ev.meta.get("subtasks", {}).items():
                subtasks.setdefault(method, {})[st] = subtasks.get(method, {}).get(st, 0) + int(k)
    if not success:
        raise StageError("report_policy: no evaluations yet. Fix: add hand demos ([dataset] demo) and run evaluate")
    if len(trials) > 1:
        raise StageError(f"report_policy: evaluations used different trial counts {sorted(trials)}. "
                         "Fix: set one [stages.evaluate] trials and re-run evaluate")
    prog = {m: {t: round(float(np.mean(v)), 4) for t, v in d.items()} for m, d in progress.items()}
    return trials.pop(), success, prog, subtasks


def markdown(n: int, success: dict, methods: list[str], tasks: list[str]) -> str:
    head = "| task | " + " | ".join(LABELS.get(m, m) for m in methods) + " |"
    rows = [head, "|" + "---|" * (len(methods) + 1)]
    for t in tasks:
        rows.append(f"| {t} | " + " | ".join(f"{success[m].get(t, '-')}/{n}" if t in success[m] else "-"
                                             for m in methods) + " |")
    means = [np.mean([success[m][t] for t in tasks if t in success[m]]) / n * 100 for m in methods]
    rows.append("| **mean %** | " + " | ".join(f"{v:.0f}" for v in means) + " |")
    return "\n".join(rows) + "\n"


def bar_png(n: int, success: dict, methods: list[str], tasks: list[str]) -> np.ndarray:
    plt = pyplot()

    fig, ax = plt.subplots(figsize=(1.6 + 1.4 * len(tasks), 3.2), dpi=100)
    w = 0.8 / len(methods)
    for i, m in enumerate(methods):
        ax.bar(np.arange(len(tasks)) + i * w, [success[m].get(t, 0) for t in tasks], w, label=LABELS.get(m, m))
    ax.set_xticks(np.arange(len(tasks)) + 0.4 - w / 2, tasks, fontsize=8)
    ax.set_ylim(0, n)
    ax.set_ylabel(f"successes of {n}")
    ax.legend(fontsize=6, ncol=3)
    fig.tight_layout()
    return png_array(fig)


def run(p: ReportPolicyParams, inputs) -> Artefact:
    n, success, progress, subtasks = tables(inputs)
    methods = [m for m in METHODS if m in success] + sorted(set(success) - set(METHODS))
    tasks = sorted({t for d in success.values() for t in d}, key=lambda t: (t == "cook", t))
    arrays = {"png": bar_png(n, success, methods, tasks)} if p.plot else {}
    js = {"trials": n, "success": success, "progress": progress, "subtasks": subtasks}
    return REPORT.artefact(arrays, {"json": js, "markdown": markdown(n, success, methods, tasks)})


STAGE = STAGES.add(Stage("report_policy", 1, ReportPolicyParams, REPORT, run,
                         doc="policy success per method and task: JSON, Markdown and a bar chart"))
