"""Rerun recording of report_retrieval: the PNG plot and the Markdown tables."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("report_retrieval")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    views = []
    if "png" in output.arrays and output.arrays["png"].size:
        stream.log("plot", rr.EncodedImage(contents=np.asarray(output.arrays["png"], np.uint8).tobytes(),
                                           media_type="image/png"), static=True)
        views.append(rrb.Spatial2DView(origin=stream.path("plot"), name="precision@K"))
    stream.log("tables", rr.TextDocument(output.meta["markdown"], media_type=rr.MediaType.MARKDOWN), static=True)
    views.append(rrb.TextDocumentView(origin=stream.path("tables")))
    return rrb.Blueprint(rrb.Horizontal(*views), collapse_panels=True)
