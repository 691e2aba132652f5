"""Rerun recording of touch: each sub-trajectory's first frame with the point its effector went to
(the contact point, on the frame timeline at the sub-trajectory's start), the tip window moved from
it by the tip offset (if the touch ran with one), and its touched-colour histogram as a tensor (what
retrieval compares with ``touch_weight``); beside it the sub-trajectory's last frame with the same tip
point, labelled with ``moved`` and ``left`` (did the object stay there: ``moved_weight``)."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("touch")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    from pipeline.stages._frames import frames_of

    hist = output.arrays["hist"]  # (S, D)
    contact, xy = output.arrays["contact"], output.arrays["xy_px"]  # (S,), (S, 2) px
    bounds = inputs["paths"].arrays["bounds"].astype(np.int64)  # (S, 2) [start, end)
    _, frames = frames_of(inputs["episode"], output.meta.get("camera") or "")
    scale = frames.shape[2] / 128.0  # the meta's px are at 128 px
    radius = float(output.meta.get("sigma_px", 10.0)) * scale  # px in this image
    tip_on = float(output.meta.get("tip_weight") or 0.0) > 0
    tip_r = float(output.meta.get("tip_sigma_px") or 0.0) * scale
    tip_xy = xy + np.asarray(output.meta.get("tip_offset_px") or (0.0, 0.0), np.float32) * scale  # (S, 2) px
    moved = output.arrays.get("moved")  # (S,) or None (touch schema < v3)
    left = output.arrays.get("left")  # (S,) or None
    for s, (a, b) in enumerate(bounds):
        stream.set_time("frame", sequence=int(a))
        stream.log("first_frame", rr.Image(frames[a]))
        stream.log("first_frame/contact_point", rr.Points2D([xy[s]], radii=[1.0], colors=[[255, 255, 255]],
                                                            labels=[f"sub-trajectory {s}: contact at frame {int(contact[s])}"]))
        stream.log("first_frame/window", rr.Boxes2D(centers=[xy[s]], half_sizes=[[radius, radius]],
                                                    colors=[[255, 255, 255]]))  # +-1 sigma of the Gaussian
        if tip_on:
            stream.log("first_frame/tip_window", rr.Boxes2D(centers=[tip_xy[s]], half_sizes=[[tip_r, tip_r]],
                                                            colors=[[255, 0, 255]], labels=["tip"]))
        if moved is not None:
            label = f"moved {float(moved[s]):.2f}" + ("" if left is None or left[s] < 0 else f", left: colour bin {int(left[s])}")
            stream.log("last_frame", rr.Image(frames[int(b) - 1]))
            stream.log("last_frame/tip_point", rr.Points2D([tip_xy[s]], radii=[1.5], colors=[[255, 0, 255]], labels=[label]))
    stream.log("histograms", rr.Tensor(hist.astype(np.float32), dim_names=["sub_trajectory", "colour_bin"]), static=True)
    stream.log("summary", rr.TextDocument(
        f"{len(hist)} sub-trajectories; window sigma {output.meta.get('sigma_px')} px (at 128 px) around the contact "
        "point (lowest image point in the second half), read in each sub-trajectory's first frame"
        + (f"; tip window (magenta) sigma {output.meta.get('tip_sigma_px')} px, offset "
           f"{output.meta.get('tip_offset_px')} px, weight {output.meta.get('tip_weight')}" if tip_on else "")),
        static=True)
    views = [rrb.Spatial2DView(origin=stream.path("first_frame"), name="where it went")]
    if moved is not None:
        views.append(rrb.Spatial2DView(origin=stream.path("last_frame"), name="what was left there"))
    return rrb.Blueprint(rrb.Vertical(rrb.Horizontal(*views),
                                      rrb.TensorView(origin=stream.path("histograms"), name="touched colours"),
                                      rrb.TextDocumentView(origin=stream.path("summary"))),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
