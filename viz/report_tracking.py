"""Rerun recording of report_tracking: the Markdown table and the error-distribution plot."""
from __future__ import annotations

from viz import RECORDERS


@RECORDERS.register("report_tracking")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    stream.log("report", rr.TextDocument(output.meta["markdown"], media_type=rr.MediaType.MARKDOWN), static=True)
    views = [rrb.TextDocumentView(origin=stream.path("report"))]
    if "png" in output.arrays:
        stream.log("plot", rr.EncodedImage(contents=output.arrays["png"].tobytes(), media_type="image/png"), static=True)
        views.append(rrb.Spatial2DView(origin=stream.path("plot")))
    return rrb.Blueprint(rrb.Horizontal(*views), collapse_panels=False)
