"""Rerun recording of evaluation: the kept rollouts' views and actions per step, and the scores."""
from __future__ import annotations

from viz import RECORDERS


@RECORDERS.register("evaluate")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    a, m = output.arrays, output.meta
    trials = sorted({k.split("/")[1] for k in a if k.startswith("rollout/")})
    cams = sorted({k.split("/")[-1] for k in a if k.startswith("rollout/") and "/frames/" in k})
    for tr in trials:
        act = a.get(f"rollout/{tr}/action")
        n = max([len(a[f"rollout/{tr}/frames/{c}"]) for c in cams if f"rollout/{tr}/frames/{c}" in a] + [0])
        for t in range(n):
            stream.set_time("step", sequence=t)
            for c in cams:
                fr = a.get(f"rollout/{tr}/frames/{c}")
                if fr is not None and t < len(fr):
                    stream.log(f"trial_{tr}/{c}", rr.Image(fr[t]))
            if act is not None and t < len(act):
                for j, v in enumerate(act[t]):
                    stream.log(f"trial_{tr}/action/{j}", rr.Scalars(float(v)))
    stream.log("scores/success", rr.BarChart(a["success"].astype("float32")), static=True)
    stream.log("scores/progress", rr.BarChart(a["progress"].astype("float32")), static=True)
    for name in ("closest_xy_m", "z_gap_m"):  # per-trial diagnostics from sim state (scoring only)
        if f"diag/{name}" in a:
            stream.log(f"scores/{name}", rr.BarChart(a[f"diag/{name}"].astype("float32")), static=True)
    text = (f"# {m.get('method')} on {m.get('task')}\n\nsuccesses: {int(a['success'].sum())}/{m.get('trials')}\n\n"
            f"subtasks: {m.get('subtasks')}\n\nhorizon: {m.get('horizon')}, execution: {m.get('execution')}")
    stream.log("scores/summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    views = [rrb.Spatial2DView(origin=f"trial_{tr}/{c}") for tr in trials[:1] for c in cams]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views) if views else rrb.TextDocumentView(origin="scores/summary"),
                                        rrb.Vertical(rrb.BarChartView(origin="scores/success"),
                                                     rrb.BarChartView(origin="scores/closest_xy_m"),
                                                     rrb.TextDocumentView(origin="scores/summary"))))
