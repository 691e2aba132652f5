"""One log's journey: every per-log node's recording merged into one ``.rrd`` with one blueprint.

All of a log's recordings already share one recording id (``viz.journey_id``), so their chunks
merge into one recording: frames, the query point and the track on ``/camera/<name>``, segments,
paths, embeddings, retrieval hits, fine-tuning and rollouts, on one ``frame`` timeline. The
blueprint is built from the entity paths present:

    | cameras (frames + query point + track) | track x/y, segments, embedding distances | tabs: paths, |
    |                                        |                                          | retrieval, … |
"""
from __future__ import annotations

import os
import tempfile

from viz import JOURNEY_APP, journey_id


def entity_paths(rrd_path: str) -> list[str]:
    """Entity paths of the first recording in an .rrd file (Rerun's own reader)."""
    from rerun.chunk import RrdReader

    return sorted(RrdReader(rrd_path).store().schema().entity_paths())


def blueprint(paths: list[str]):
    import rerun.blueprint as rrb

    paths = ["/" + p.strip("/") for p in paths]

    def has(prefix: str) -> bool:
        return any(p == prefix or p.startswith(prefix + "/") for p in paths)

    roots = sorted({p.split("/")[1] for p in paths if p.count("/") >= 1 and not p.startswith("/__")})
    cams = sorted({p.split("/")[2] for p in paths if p.startswith("/camera/") and p.count("/") >= 2})
    left = [rrb.Spatial2DView(origin=f"/camera/{c}", name=f"{c}: frames, query point, track") for c in cams]
    middle = [rrb.TimeSeriesView(origin=o, name=n) for o, n in (
        ("/track/plot", "track x, y (px), visible"), ("/segment/timeline", "segments"),
        ("/embed/distance", "embedding distance to first / last frame"), ("/ingest/joints/position_rad", "joints (rad)"))
        if has(o)]
    tabs = []
    if has("/paths/paths"):
        tabs.append(rrb.Spatial2DView(origin="/paths/paths", name="paths"))
    for r in (r for r in roots if r.startswith("retrieve")):
        hits = sorted({p.split("/")[3] for p in paths if p.startswith(f"/{r}/match/")}, key=int)[:4]
        tabs.append(rrb.Grid(rrb.Spatial2DView(origin=f"/{r}/hand", name="hand paths"),
                             *[rrb.Spatial2DView(origin=f"/{r}/match/{h}", name=f"hit {h}") for h in hits],
                             rrb.BarChartView(origin=f"/{r}/weights", name="weights"), name=r))
    if has("/embed/embedding"):
        tabs.append(rrb.TensorView(origin="/embed/embedding", name="embeddings"))
    for r in (r for r in roots if r.startswith("finetune")):
        tabs.append(rrb.TimeSeriesView(origin=f"/{r}/train/loss", name=f"{r} loss"))
    for r in (r for r in roots if r.startswith("evaluate")):
        views = sorted({"/".join(p.split("/")[:4]) for p in paths if p.startswith(f"/{r}/trial_") and "/action" not in p})
        tabs.append(rrb.Horizontal(*[rrb.Spatial2DView(origin=v) for v in views[:2]],
                                   rrb.BarChartView(origin=f"/{r}/per_trial/progress", name="progress per trial"),
                                   name=r))
    docs = [rrb.TextDocumentView(origin=p, name=p.split("/")[1]) for p in paths if p.endswith("/summary")]
    if docs:
        tabs.append(rrb.Tabs(*docs, name="summaries"))
    columns = [rrb.Vertical(*views) for views in (left, middle) if views]
    if tabs:
        columns.append(rrb.Tabs(*tabs))
    return rrb.Blueprint(rrb.Horizontal(*columns), rrb.TimePanel(timeline="frame"), collapse_panels=True)


def journey(rrds: list[bytes], log_id: str, out_path: str) -> list[str]:
    """Merge ``rrds`` (one log's recordings) into ``out_path``; returns the journey's entity paths."""
    import rerun as rr
    from rerun.chunk import RrdReader

    rec = rr.RecordingStream(application_id=JOURNEY_APP, recording_id=journey_id(log_id))
    rec.save(out_path)
    paths: set[str] = set()
    with tempfile.TemporaryDirectory() as d:
        for i, data in enumerate(rrds):
            part = os.path.join(d, f"{i}.rrd")
            with open(part, "wb") as f:
                f.write(data)
            store = RrdReader(part).store()
            paths.update(store.schema().entity_paths())
            rec.send_chunks(store)
        rec.send_blueprint(blueprint(sorted(paths)), make_active=True, make_default=True)
        rec.flush()
        del rec
    return sorted(paths)
