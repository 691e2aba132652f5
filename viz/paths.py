"""Rerun recording of paths: each sub-trajectory's relative path, integrated from (0, 0) in
image-normalised units x 100 (one coloured line strip per segment), and its steps over time."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


def _colour(s: int) -> tuple[int, int, int]:
    import colorsys

    r, g, b = colorsys.hsv_to_rgb((s * 0.618) % 1.0, 0.8, 0.95)
    return int(r * 255), int(g * 255), int(b * 255)


@RECORDERS.register("paths")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    rel, off = output.arrays["rel_xy"].astype(np.float64), output.arrays["offsets"]  # (N, 2), (S+1,)
    bounds = output.arrays["bounds"]
    for s in range(len(off) - 1):
        steps = rel[off[s]:off[s + 1]]  # (n-1, 2) normalised steps of segment s
        pts = np.vstack([np.zeros((1, 2)), np.cumsum(steps, axis=0)]) * 100.0  # (n, 2)
        a, b = bounds[s]
        stream.log(f"paths/segment_{s:03d}", rr.LineStrips2D([pts], colors=[_colour(s)], radii=0.15,
                                                             labels=[f"{s}: [{a}, {b})"]), static=True)
        if len(steps):
            t = rr.TimeColumn("frame", sequence=np.arange(a, a + len(steps)))
            for d, name in enumerate(("dx", "dy")):
                stream.send_columns(f"steps/{name}", indexes=[t], columns=rr.Scalars.columns(scalars=steps[:, d]))
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin=stream.path("paths"), name="relative paths (x100)"),
                                        rrb.TimeSeriesView(origin=stream.path("steps"), name="steps")), collapse_panels=False)
