"""Rerun recording of point: the query frame with the query point and how it was found."""
from __future__ import annotations

from viz import RECORDERS
from viz.track import ORANGE, episode_frames


@RECORDERS.register("point")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    m = output.meta
    frames = episode_frames(inputs, m.get("camera", "external"))
    if frames is not None:
        stream.log("camera/image", rr.Image(frames[int(m["frame"])]), static=True)
    label = f"{m.get('backend')} @ frame {m['frame']}"
    stream.log("camera/image/query", rr.Points2D([[m["x_px"], m["y_px"]]], colors=[ORANGE], radii=1.5,
                                                 labels=[label]), static=True)
    text = (f"# query point\n\n- backend: {m.get('backend')}\n- frame: {m['frame']} of {m.get('n_frames')}\n"
            f"- x, y: {m['x_px']:.2f}, {m['y_px']:.2f} px (pixel i covers [i, i+1))\n- prompt: {m.get('prompt')}\n"
            f"- note: {m.get('note')}")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin="camera", name="query frame"),
                                        rrb.TextDocumentView(origin="summary")), collapse_panels=False)
