"""Rerun recording of ingest: every camera (journey-wide ``/camera/<name>``, which point and track draw
on) on the log's ``time`` and ``frame`` timelines, plus joint and action plots."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


def _jpeg(rgb: np.ndarray) -> bytes:
    import cv2

    return cv2.imencode(".jpg", np.ascontiguousarray(rgb[..., ::-1]), [cv2.IMWRITE_JPEG_QUALITY, 90])[1].tobytes()


def _plot(rr, stream, base: str, times, values: np.ndarray, names: list[str]) -> None:
    for j in range(values.shape[1]):  # one entity per series: (T,) scalars each
        name = names[j] if j < len(names) else str(j)
        stream.send_columns(f"{base}/{name}", indexes=times, columns=rr.Scalars.columns(scalars=values[:, j]))


@RECORDERS.register("ingest")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    a, m = output.arrays, output.meta
    times = [rr.TimeColumn("time", timestamp=a["t_ns"].astype("datetime64[ns]")),
             rr.TimeColumn("frame", sequence=np.arange(len(a["t_ns"])))]  # frame: the journey's timeline
    cams = [c for c in m.get("cameras", []) if f"frames/{c}" in a]
    for c in cams:
        fr = a[f"frames/{c}"]  # (T, H, W, 3) uint8
        blobs = [_jpeg(f) for f in fr]  # ~10x smaller recordings than raw pixels
        stream.log(f"/camera/{c}", rr.EncodedImage.from_fields(media_type="image/jpeg"), static=True)
        stream.send_columns(f"/camera/{c}", indexes=times, columns=rr.EncodedImage.columns(blob=blobs))
    plots = []
    for key, base, names in (("joint_pos_rad", "joints/position_rad", m.get("joint_names", [])),
                             ("joint_vel_rad_s", "joints/velocity_rad_s", m.get("joint_names", [])),
                             ("action", "action", m.get("action_names", []))):
        if key in a and a[key].size:
            _plot(rr, stream, base, times, np.asarray(a[key], np.float64), list(names))
            plots.append(rrb.TimeSeriesView(origin=stream.path(base), name=base))
    text = (f"# {m.get('kind')} log {str(m.get('log_id', ''))[:12]}\n\n- format: {m.get('source_format')}\n"
            f"- frames: {len(a['t_ns'])} at {m.get('fps')} Hz, {m.get('width')}x{m.get('height')} px\n"
            f"- topics: {m.get('topics')}\n- task: {m.get('task')}, subtasks: {m.get('n_subtasks')}")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    views = [rrb.Spatial2DView(origin=f"/camera/{c}", name=c) for c in cams]
    right = plots or [rrb.TextDocumentView(origin=stream.path("summary"))]
    return rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views), rrb.Vertical(*right)),
                         rrb.TimePanel(timeline="time"), collapse_panels=False)
