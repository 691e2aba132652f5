"""Rerun recording of evaluation: the kept rollouts' views and actions per rollout step, and per
trial its success (0/1) and progress (share of the task done, in [0, 1]). A long-horizon demo's
sequenced cue (issue 27) adds, per step, the cue on each view (``cue``), the active sub-trajectory
(``subtask``) and the sequencer's switch signal (``switch_signal``: the arm's joint speed, rad/s).

``log_evaluation`` is shared with ``viz/report_policy.py``, which draws every evaluation of a run."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS
from viz.track import log_frames


def log_evaluation(rr, stream, base: str, ev) -> list[str]:
    """Log one evaluation artefact under ``base``; returns the entity paths of the kept views."""
    a, m = ev.arrays, ev.meta
    base = f"{base}/" if base else ""  # relative to the stream's root
    trials = sorted({int(k.split("/")[1]) for k in a if k.startswith("rollout/")})
    views = []
    for tr in trials:
        for key in sorted(k for k in a if k.startswith(f"rollout/{tr}/frames/")):
            fr = np.asarray(a[key], np.uint8)  # (n_steps, S, S, 3)
            path = f"{base}trial_{tr}/{key.split('/')[-1]}"
            log_frames(rr, stream, path, fr, rr.TimeColumn("rollout_step", sequence=np.arange(len(fr))))
            views.append(path)
        cue = a.get(f"rollout/{tr}/cue")
        if cue is not None and len(cue):
            steps = rr.TimeColumn("rollout_step", sequence=np.arange(len(cue)))
            for path in [v for v in views if v.startswith(f"{base}trial_{tr}/")]:
                size = float(np.asarray(a[f"rollout/{tr}/frames/{path.split('/')[-1]}"]).shape[2])
                stream.send_columns(f"{path}/cue", indexes=[steps], columns=[
                    *rr.Points2D.columns(positions=np.asarray(cue, np.float32) * size,
                                         radii=np.full(len(cue), 1.5, np.float32)).partition([1] * len(cue))])
            for name in ("subtask", "switch_signal"):
                if f"rollout/{tr}/{name}" in a:
                    stream.send_columns(f"{base}trial_{tr}/{name}", indexes=[steps], columns=rr.Scalars.columns(
                        scalars=np.asarray(a[f"rollout/{tr}/{name}"], np.float64)))
        act = a.get(f"rollout/{tr}/action")
        if act is not None and len(act):
            steps = rr.TimeColumn("rollout_step", sequence=np.arange(len(act)))
            for j in range(act.shape[1]):
                stream.send_columns(f"{base}trial_{tr}/action/{j}", indexes=[steps],
                                    columns=rr.Scalars.columns(scalars=np.asarray(act[:, j], np.float64)))
    succ, prog = a["success"].astype(np.float32), a["progress"].astype(np.float32)  # (trials,) each
    stream.log(f"{base}per_trial/success", rr.BarChart(succ), static=True)
    stream.log(f"{base}per_trial/progress", rr.BarChart(prog), static=True)
    for name in ("closest_xy_m", "z_gap_m"):  # per-trial diagnostics from sim state (scoring only)
        if f"diag/{name}" in a:
            stream.log(f"{base}per_trial/{name}", rr.BarChart(np.asarray(a[f"diag/{name}"], np.float32)), static=True)
    marks = " ".join(f"{i}:{'ok' if s else '--'}({p:.2f})" for i, (s, p) in enumerate(zip(succ, prog)))
    text = (f"# {m.get('method')} on {m.get('task')}\n\nsuccesses: {int(succ.sum())}/{len(succ)}\n\n"
            f"per trial (success, progress): {marks}\n\nsubtasks: {m.get('subtasks')}\n\n"
            f"horizon: {m.get('horizon')}, execution: {m.get('execution')}, seeds: {m.get('seeds')}")
    stream.log(f"{base}summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return views


@RECORDERS.register("evaluate")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    views = [rrb.Spatial2DView(origin=stream.path(v)) for v in log_evaluation(rr, stream, "", output)[:2]]
    summary = rrb.TextDocumentView(origin=stream.path("summary"))
    if "rollout/0/subtask" in output.arrays:  # a sequenced cue: the active subtask and the switch signal
        views.append(rrb.TimeSeriesView(origin=stream.path("trial_0"), name="subtask and switch signal",
                                        contents=["$origin/subtask", "$origin/switch_signal"]))
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views) if views else summary,
                                        rrb.Vertical(rrb.BarChartView(origin=stream.path("per_trial/success")),
                                                     rrb.BarChartView(origin=stream.path("per_trial/progress")),
                                                     rrb.BarChartView(origin=stream.path("per_trial/closest_xy_m")),
                                                     summary)),
                         rrb.TimePanel(timeline="rollout_step"))
