"""Rerun recording of track: the tracked point per frame, the whole track as a line strip coloured
by visibility (green: tracked, red: lost and filled), and x/y over time. The frames themselves are
ingest's (``/camera/<name>``): the journey of the log shows them together."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS

GREEN, RED, ORANGE = (40, 220, 90), (230, 50, 50), (255, 160, 0)


def jpeg(rgb: np.ndarray) -> bytes:
    import cv2

    return cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()


def log_frames(rr, stream, path: str, frames: np.ndarray, times) -> None:
    """Every frame as JPEG on the ``frame`` timeline (one column send)."""
    stream.log(path, rr.EncodedImage.from_fields(media_type="image/jpeg"), static=True)
    stream.send_columns(path, indexes=[times], columns=rr.EncodedImage.columns(blob=[jpeg(f) for f in frames]))


def episode_frames(inputs, camera: str) -> np.ndarray | None:
    ep = inputs.get("episode")
    return None if ep is None else ep.arrays.get(f"frames/{camera}")


def track_strips(xy: np.ndarray, visible: np.ndarray) -> tuple[list[np.ndarray], list[tuple[int, int, int]]]:
    """(T, 2) track -> one 2-point strip per step, green where both ends were tracked, else red."""
    strips = [xy[t:t + 2] for t in range(len(xy) - 1)]
    colours = [GREEN if visible[t] and visible[t + 1] else RED for t in range(len(xy) - 1)]
    return strips, colours


@RECORDERS.register("track")
def record(rr, stream, params, inputs, output):
    """Drawn journey-wide on ``/camera/<name>`` (ingest logs the frames there; open the log's journey)."""
    import rerun.blueprint as rrb

    xy, vis = output.arrays["xy_px"].astype(np.float32), output.arrays["visible"].astype(bool)  # (T, 2), (T,)
    cam, T = output.meta.get("camera", "external"), len(xy)
    times = rr.TimeColumn("frame", sequence=np.arange(T))
    strips, colours = track_strips(xy, vis)
    stream.log(f"/camera/{cam}/track", rr.LineStrips2D(strips, colors=colours, radii=0.3), static=True)
    stream.send_columns(f"/camera/{cam}/point", indexes=[times], columns=[
        *rr.Points2D.columns(positions=xy, colors=np.where(vis[:, None], GREEN, RED).astype(np.uint8),
                             radii=np.full(T, 1.2, np.float32)).partition([1] * T)])
    for d, name in enumerate(("x_px", "y_px")):
        stream.send_columns(f"plot/{name}", indexes=[times], columns=rr.Scalars.columns(scalars=xy[:, d].astype(np.float64)))
    stream.send_columns("plot/visible", indexes=[times], columns=rr.Scalars.columns(scalars=vis.astype(np.float64)))
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin=f"/camera/{cam}", name=f"track on {cam}"),
                                        rrb.TimeSeriesView(origin=stream.path("plot"), name="x, y, visible")),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
