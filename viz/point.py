"""Rerun recording of point: the query frame with the query point and how it was found.

The point is also drawn journey-wide on ``/camera/<name>/query``, over ingest's frames."""
from __future__ import annotations

from viz import RECORDERS
from viz.track import ORANGE, episode_frames


@RECORDERS.register("point")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    m = output.meta
    cam = m.get("camera", "external")
    frames = episode_frames(inputs, cam)
    if frames is not None:
        stream.log("query_frame", rr.Image(frames[int(m["frame"])]), static=True)
    label = f"{m.get('backend')} @ frame {m['frame']}"
    for where in ("query_frame/query", f"/camera/{cam}/query"):
        stream.log(where, rr.Points2D([[m["x_px"], m["y_px"]]], colors=[ORANGE], radii=1.5, labels=[label]), static=True)
    text = (f"# query point\n\n- backend: {m.get('backend')}\n- frame: {m['frame']} of {m.get('n_frames')}\n"
            f"- x, y: {m['x_px']:.2f}, {m['y_px']:.2f} px (pixel i covers [i, i+1))\n- prompt: {m.get('prompt')}\n"
            f"- note: {m.get('note')}")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin=stream.path("query_frame"), name="query frame"),
                                        rrb.TextDocumentView(origin=stream.path("summary"))), collapse_panels=False)
