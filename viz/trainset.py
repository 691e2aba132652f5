"""Rerun recording of trainset: the windows a fine-tune trains on, per play log, and their weights.

A bar chart holds the weights in the trainset's canonical order (by play log, then window); a table
lists play log, window [start, end) in frames and weight.
"""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("trainset")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    a, m = output.arrays, output.meta
    stream.log("weights", rr.BarChart(np.asarray(a["weight"], np.float64)), static=True)  # (K,)
    rows = ["| # | play log | window [start, end) | weight |", "|---|---|---|---|"]
    for j, (li, win, w) in enumerate(zip(a["log_index"], a["window"], a["weight"])):
        rows.append(f"| {j} | {m['log_ids'][int(li)][:10]} | {[int(v) for v in win]} | {float(w):.3f} |")
    text = (f"# trainset ({m.get('method')}, task {m.get('task')})\n\n{len(a['weight'])} windows from "
            f"{len(m['log_ids'])} play logs\n\n" + "\n".join(rows))
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.BarChartView(origin=stream.path("weights"), name="weights"),
                                        rrb.TextDocumentView(origin=stream.path("summary"), name="windows")))
