"""Rerun recording of groundtruth: every /sim/ series on the log's time timeline, and the labels."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("groundtruth")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    a, m = output.arrays, output.meta
    names = [n for n in m.get("names", []) if n in a]
    if names:
        times = [rr.TimeColumn("time", timestamp=a["t_ns"].astype("datetime64[ns]")),
                 rr.TimeColumn("frame", sequence=np.arange(len(a["t_ns"])))]
        for n in names:
            v = np.asarray(a[n], np.float64).reshape(len(a["t_ns"]), -1)  # (T, D)
            for d in range(v.shape[1]):
                stream.send_columns(f"sim/{n}/{d}", indexes=times, columns=rr.Scalars.columns(scalars=v[:, d]))
    labels = m.get("labels", [])
    text = (f"# ground truth ({len(names)} series)\n\n- labels: {', '.join(map(str, labels)) or '-'}\n"
            f"- scene: {m.get('scene')}\n- names: {', '.join(names) or 'none: no /sim/ topics in this log'}")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    views = [rrb.TimeSeriesView(origin=stream.path(f"sim/{n}"), name=n) for n in names[:6]]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views) if views else rrb.TextDocumentView(origin=stream.path("summary")),
                                        rrb.TextDocumentView(origin=stream.path("summary"))))
