"""Rerun recording of report_policy: the success table and plot, and every evaluation behind it:
per task and method the kept rollouts (``<task>/<method>/trial_<i>/<camera>`` on ``rollout_step``)
and each trial's success and progress as bar charts (one bar per trial)."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS
from viz.evaluate import log_evaluation


@RECORDERS.register("report_policy")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    stream.log("table", rr.TextDocument(output.meta["markdown"], media_type=rr.MediaType.MARKDOWN), static=True)
    overview = [rrb.TextDocumentView(origin=stream.path("table"), name="success per task and method")]
    if "png" in output.arrays and output.arrays["png"].size:
        stream.log("plot", rr.EncodedImage(contents=np.asarray(output.arrays["png"], np.uint8).tobytes(),
                                           media_type="image/png"), static=True)
        overview.append(rrb.Spatial2DView(origin=stream.path("plot"), name="successes"))
    cells: dict[str, list] = {}  # task -> one column of views per method
    for name in sorted(inputs):
        method = name.removeprefix("evaluate_")
        for lid in sorted(inputs[name]):
            ev = inputs[name][lid]
            task = ev.meta.get("task", lid[:8])
            base = f"{task}/{method}"
            views = log_evaluation(rr, stream, base, ev)
            col = [rrb.Spatial2DView(origin=stream.path(views[0]), name=f"{method} trial 0")] if views else []
            col.append(rrb.BarChartView(origin=stream.path(f"{base}/per_trial/progress"), name=f"{method} progress"))
            cells.setdefault(task, []).append(rrb.Vertical(*col))
    tabs = [rrb.Horizontal(*overview, name="table")] + [rrb.Grid(*cols, name=task) for task, cols in sorted(cells.items())]
    return rrb.Blueprint(rrb.Tabs(*tabs), rrb.TimePanel(timeline="rollout_step"), collapse_panels=True)
