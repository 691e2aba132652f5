"""Stage ``report_retrieval``: precision@K per task and method, camera shift and OOD tables.

JSON: ``{"k": 25, "precision": {method: {task: n_relevant}}, "camera_shift": {method: {axis:
{deg: n}}}, "ood": {method: {task: n}}, "spread": {group: ... {mean, std, min, max, n}},
"hand_boundary_f1": {task: {f1, ...}}, "summary": ..., "goals": {goal: {met, reached, need}},
"demos": [...]}``; each cell is the mean over its demos (demo seeds). The rule for "relevant" is
in ``pipeline/retrieval/scoring.py``. Also a Markdown table (mean ± std) and a PNG.
When standard demos recorded in the affordances world (ground-truth scene ``world``) of its
grouped tasks (``sim.tasks.GROUPS``: one object, several behaviours) are scored, ``"groups":
{group: [task, ...]}`` lists the groups present, the Markdown puts each group's tasks side by side
for every method, and goal ``hand_grouped_each_task`` asks HAND for 20 of 25 on each (issue 26);
a report without them (the kitchen's) is byte for byte what it always was.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.errors import HandError
from pipeline.retrieval.scoring import score
from pipeline.stages._plot import png_array, pyplot
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import REPORT

NAMES = {"hand": "HAND", "no_vf": "HAND-VF", "strap": "STRAP", "random": "Random", "oracle": "Oracle"}


@dataclass(frozen=True)
class ReportRetrievalParams:
    k: int = 25  # precision@K: the paper's Table 1 counts relevant items among the top 25

    def __post_init__(self):
        check(self.k >= 1, f"k must be >= 1, got {self.k}")


def _goals(rep: dict) -> dict:
    """Each goal of the retrieval issues that this report measured: met, the figure reached (the worst
    cell) and what it needs. A goal with nothing to measure (no camera-shift or OOD probes, no cook
    demo, no task outside the affordances world's groups) is left out, not reported as missed; the
    standard-task goal scores the tasks outside every group (a grouped task has its own goal)."""
    prec, k = rep["precision"], rep["k"]
    hand, strap = prec.get("hand", {}), prec.get("strap", {})
    in_group = {t for ts in (rep.get("groups") or {}).values() for t in ts}
    mean = lambda d: float(np.mean(list(d.values()))) if d else float("nan")  # noqa: E731
    shifts = [v for ax in rep["camera_shift"].get("hand", {}).values() for v in ax.values()]
    ood = list(rep["ood"].get("hand", {}).values())
    cook = rep["hand_boundary_f1"].get("cook", {}).get("f1")
    worst = lambda xs: min(xs) if xs else None  # noqa: E731
    ratio = mean(hand) / mean(strap) if hand and strap and mean(strap) > 0 else None
    rows = {
        "hand_each_task": (worst([v for t, v in hand.items() if t not in in_group]), round(22 * k / 25, 2)),
        "hand_x_strap": (None if ratio is None else round(ratio, 2), 3.0),
        "hand_every_shift": (worst(shifts), round(18 * k / 25, 2)),
        "hand_ood_each_task": (worst(ood), round(18 * k / 25, 2)),
        "cook_hand_boundary_f1": (cook, 0.8),
    }
    if rep.get("groups"):
        grouped = [hand[t] for ts in rep["groups"].values() for t in ts if t in hand]
        rows["hand_grouped_each_task"] = (worst(grouped), round(20 * k / 25, 2))
    return {g: {"met": bool(r >= need), "reached": r, "need": need} for g, (r, need) in rows.items() if r is not None}


def task_groups(tasks) -> dict[str, list[str]]:
    """The affordances world's task groups (sim.tasks.GROUPS) that have a task in ``tasks``, each with
    those of its tasks; {} without the simulator or without grouped demos."""
    try:
        from sim.tasks import GROUPS
    except ImportError:
        return {}
    have = set(tasks)
    return {g: [t for t in ts if t in have] for g, ts in GROUPS.items() if have & set(ts)}


def _cell(rep: dict, group: str, *path) -> str:
    node = rep["spread"].get(group, {})
    for key in path:
        node = node.get(key, {}) if isinstance(node, dict) else {}
    if not node:
        return "-"
    return f"{node['mean']:g} ± {node['std']:g}" if node["n"] > 1 else f"{node['mean']:g}"


def markdown(rep: dict) -> str:
    k = rep["k"]
    tasks = sorted({t for d in rep["precision"].values() for t in d})
    lines = [f"### Retrieval: relevant of top {k} (standard demos; mean ± std over demo seeds)", "",
             "| method | " + " | ".join(tasks) + " | mean |", "|---" * (len(tasks) + 2) + "|"]
    for m, d in rep["precision"].items():
        got = [d[t] for t in tasks if t in d]
        avg = f"{np.mean(got):.1f}" if got else "-"
        lines.append(f"| {NAMES.get(m, m)} | " + " | ".join(_cell(rep, "precision", m, t) for t in tasks) + f" | {avg} |")
    if rep.get("groups"):
        methods = list(rep["precision"])
        lines += ["", f"### Task groups: one object, the motion decides (relevant of top {k})", "",
                  "| group | task | " + " | ".join(NAMES.get(m, m) for m in methods) + " |",
                  "|---" * (len(methods) + 2) + "|"]
        for g in sorted(rep["groups"]):
            for t in rep["groups"][g]:
                lines.append(f"| {g} | {t} | " + " | ".join(_cell(rep, "precision", m, t) for m in methods) + " |")
    cols = sorted({(a, g) for d in rep["camera_shift"].values() for a, dd in d.items() for g in dd},
                  key=lambda x: (x[0], int(x[1])))
    if cols:
        lines += ["", f"### Camera shift: relevant of top {k} (mean ± std over tasks and demo seeds)", "",
                  "| method | " + " | ".join(f"{a} {g} deg" for a, g in cols) + " |", "|---" * (len(cols) + 1) + "|"]
        for m in rep["camera_shift"]:
            lines.append(f"| {NAMES.get(m, m)} | " + " | ".join(_cell(rep, "camera_shift", m, a, g) for a, g in cols) + " |")
    if rep["ood"]:
        ot = sorted({t for d in rep["ood"].values() for t in d})
        lines += ["", f"### Out-of-distribution scene: relevant of top {k}", "",
                  "| method | " + " | ".join(ot) + " |", "|---" * (len(ot) + 1) + "|"]
        for m in rep["ood"]:
            lines.append(f"| {NAMES.get(m, m)} | " + " | ".join(_cell(rep, "ood", m, t) for t in ot) + " |")
    if rep["hand_boundary_f1"]:
        lines += ["", "Hand-demo boundary F1 (HAND's sub-trajectories vs the sim's subtasks): " + ", ".join(
            f"{t} {v['f1']} (per demo {v['per_demo']})" for t, v in rep["hand_boundary_f1"].items())]
    lines += ["", "Goals: " + ", ".join(f"{g}: {'met' if v['met'] else 'MISSED'} ({v['reached']}, need {v['need']})"
                                        for g, v in rep["goals"].items()), ""]
    return "\n".join(lines)


def plot_png(rep: dict) -> np.ndarray:
    plt = pyplot()

    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 4))
    methods = list(rep["precision"])
    tasks = sorted({t for d in rep["precision"].values() for t in d})
    w = 0.8 / max(len(methods), 1)
    for i, m in enumerate(methods):
        ax1.bar(np.arange(len(tasks)) + i * w, [rep["precision"][m].get(t, 0) for t in tasks], w, label=NAMES.get(m, m))
    ax1.set_xticks(np.arange(len(tasks)) + 0.4 - w / 2, tasks, rotation=20, fontsize=7)
    ax1.set_ylim(0, rep["k"])
    ax1.set_ylabel(f"relevant of top {rep['k']}")
    ax1.set_title("standard demos")
    if methods:
        ax1.legend(fontsize=7, loc="lower right")
    for m, d in rep["camera_shift"].items():
        for axis, dd in d.items():
            xs = [0] + [int(g) for g in dd]
            base = float(np.mean(list(rep["precision"].get(m, {}).values()) or [np.nan]))
            ax2.plot(xs, [base] + list(dd.values()), "o-" if axis == "yaw" else "s--", label=f"{NAMES.get(m, m)} {axis}")
    ax2.set_xlabel("camera shift (deg)")
    ax2.set_ylim(0, rep["k"])
    ax2.set_title("camera shift")
    if rep["camera_shift"]:
        ax2.legend(fontsize=6)
    fig.tight_layout()
    return png_array(fig, dpi=90)


# the goals in _goals' order: the stored JSON's keys are sorted, so `render` puts them back
GOALS = ("hand_each_task", "hand_x_strap", "hand_every_shift", "hand_ood_each_task", "cook_hand_boundary_f1",
         "hand_grouped_each_task")


def _in_order(d: dict, order) -> dict:
    return {k: d[k] for k in [*(o for o in order if o in d), *sorted(set(d) - set(order))]}


def render(rep: dict) -> str:
    """The report's Markdown from its JSON alone (`hand report retrieval --from FILE.json`): the
    stored JSON's keys are sorted, so methods go back into NAMES order and goals into GOALS order."""
    rep = {**rep, **{g: _in_order(rep[g], NAMES) for g in ("precision", "camera_shift", "ood")}}
    rep["goals"] = _in_order(_goals(rep), GOALS)  # from the figures, so a stored goals block cannot go stale
    return markdown(rep)


def run(p: ReportRetrievalParams, inputs) -> Artefact:
    retrieved = {name[len("retrieve_"):]: d for name, d in inputs.items() if name.startswith("retrieve_")}
    if not any(retrieved.values()):
        raise HandError("no retrieved sets to score (every retrieve.* task failed or was blocked, or there are "
                        "no hand demos). Fix: see `hand status retrieve` for the upstream error")
    for d in retrieved.values():
        for a in d.values():
            a.require("retrieved")
    rep = score(retrieved, inputs.get("gt_play") or {}, inputs.get("gt_hand") or {}, p.k)
    gt_hand = inputs.get("gt_hand") or {}
    world = {lid: (gt.meta.get("scene") or {}).get("world", "kitchen") for lid, gt in gt_hand.items()}
    groups = task_groups({d["task"] for d in rep["demos"] if d["condition"] == "standard"
                          and world.get(d["log_id"], "kitchen") != "kitchen"})
    if groups:  # only for demos recorded outside the kitchen: a kitchen report is what it always was
        rep["groups"] = groups
    rep["summary"] = {m: round(float(np.mean(list(d.values()))), 2) for m, d in rep["precision"].items() if d}
    rep["goals"] = _goals(rep)
    return REPORT.artefact({"png": plot_png(rep)}, {"json": rep, "markdown": markdown(rep)})


STAGE = STAGES.add(Stage("report_retrieval", 2, ReportRetrievalParams, REPORT, run,
                         doc="precision@K per task and method, camera shift and OOD"))
