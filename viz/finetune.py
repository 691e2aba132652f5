"""Rerun recording of fine-tuning: loss curve, summary, and the retrieval weights it trained with."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS
from viz.pretrain import log_training


@RECORDERS.register("finetune")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    log_training(rr, stream, output, f"finetune ({output.meta.get('kind')}, {getattr(params, 'weighting', '')})")
    ret = inputs.get("retrieved")
    if ret is not None and len(ret.arrays.get("weight", [])):
        w = np.asarray(ret.arrays["weight"], np.float64)
        stream.log("retrieved/weight", rr.BarChart(w), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.TimeSeriesView(origin=stream.path("train/loss")),
                                        rrb.Vertical(rrb.BarChartView(origin=stream.path("retrieved/weight")),
                                                     rrb.TextDocumentView(origin=stream.path("train/summary")))))
