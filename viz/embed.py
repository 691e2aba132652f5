"""Rerun recording of embed: squared distance of each frame's embedding to the first and the
last frame's (what the visual filter compares), and the embedding matrix as a tensor."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("embed")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    e = output.arrays["emb"].astype(np.float64)  # (T, D)
    times = rr.TimeColumn("frame", sequence=np.arange(len(e)))
    for name, ref in (("to_first", e[0]), ("to_last", e[-1])):
        stream.send_columns(f"distance/{name}", indexes=[times],
                            columns=rr.Scalars.columns(scalars=((e - ref) ** 2).sum(axis=1)))
    stream.log("embedding", rr.Tensor(e[:, :256].astype(np.float32), dim_names=["frame", "dim"]), static=True)
    m = output.meta
    stream.log("summary", rr.TextDocument(f"backend {m.get('backend')}, pooling {m.get('pooling')}, D={m.get('dim')}; "
                                          f"{m.get('preprocess')}"), static=True)
    return rrb.Blueprint(rrb.Vertical(rrb.TimeSeriesView(origin=stream.path("distance"), name="squared distance"),
                                      rrb.TensorView(origin=stream.path("embedding")),
                                      rrb.TextDocumentView(origin=stream.path("summary"))),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
