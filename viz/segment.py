"""Rerun recording of segment: boundaries on the frame timeline (segment index, a marker at each
cut, one text event per segment start), with the joint speed the cuts came from (play)."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("segment")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    bounds = output.arrays["bounds"].astype(np.int64)  # (S, 2) [start, end)
    T = int(output.meta.get("n_frames", bounds[-1, 1] if len(bounds) else 0))
    times = rr.TimeColumn("frame", sequence=np.arange(T))
    seg_of = np.zeros(T)
    for s, (a, b) in enumerate(bounds):
        seg_of[a:b] = s
    stream.send_columns("timeline/segment_index", indexes=[times], columns=rr.Scalars.columns(scalars=seg_of))
    cut = np.zeros(T)
    cut[bounds[1:, 0]] = 1.0
    stream.send_columns("timeline/boundary", indexes=[times], columns=rr.Scalars.columns(scalars=cut))
    for s, (a, b) in enumerate(bounds):
        stream.set_time("frame", sequence=int(a))
        stream.log("events", rr.TextLog(f"segment {s}: frames [{a}, {b}) ({b - a} steps)"))
    ep = inputs.get("episode")
    if ep is not None and "joint_vel_rad_s" in ep.arrays:
        speed = np.linalg.norm(ep.arrays["joint_vel_rad_s"].astype(np.float64), axis=1)  # (T,) rad/s
        stream.send_columns("timeline/joint_speed_rad_s", indexes=[times], columns=rr.Scalars.columns(scalars=speed))
    return rrb.Blueprint(rrb.Vertical(rrb.TimeSeriesView(origin=stream.path("timeline"), name="segments"),
                                      rrb.TextLogView(origin=stream.path("events"), name="boundaries")),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
