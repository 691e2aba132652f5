"""One log's journey: every per-log node's recording merged into one ``.rrd`` with one blueprint.

All of a log's recordings already share one recording id (``viz.journey_id``), so their chunks
merge into one recording: frames, the query point and the track on ``/camera/<name>``, segments,
paths, embeddings and retrieval hits on one ``frame`` timeline; fine-tuning and rollouts on
their own ``train_step`` and ``rollout_step`` timelines. The blueprint is built from the entity
paths present:

    | cameras (frames + query point + track) | track x/y, segments, embedding distances | HAND's hits  |
    |                                        |                                          | paths, other |
    |                                        |                                          | methods, ... |
"""
from __future__ import annotations

import os
import tempfile

from viz import JOURNEY_APP, journey_id


def _hits(rrb, paths: list[str], root: str, n: int = 4):
    """The hand's sub-trajectory paths, the best ``n`` hits (hand blue, play orange) and the weights."""
    ranks = sorted({p.split("/")[3] for p in paths if p.startswith(f"/{root}/match/")}, key=int)[:n]
    return rrb.Grid(rrb.Spatial2DView(origin=f"/{root}/hand", name=f"{root}: hand paths"),
                    *[rrb.Spatial2DView(origin=f"/{root}/match/{h}", name=f"hit {h}") for h in ranks],
                    rrb.BarChartView(origin=f"/{root}/weights", name="weights"), name=root)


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
    retrievals = [r for r in roots if r.startswith("retrieve")]
    retrievals.sort(key=lambda r: r != "retrieve.hand")  # HAND's hits first, the baselines in tabs
    tabs = []
    if has("/paths/paths"):
        tabs.append(rrb.Spatial2DView(origin="/paths/paths", name="paths"))
    hits = [_hits(rrb, paths, r) for r in retrievals]
    tabs += hits[1:]
    if has("/embed/embedding"):
        tabs.append(rrb.TensorView(origin="/embed/embedding", name="embeddings"))
    tunes = [r for r in roots if r.startswith("finetune")]
    if tunes:  # on the train_step timeline: pick it in the time panel
        tabs.append(rrb.TimeSeriesView(origin="/", contents=[f"+ /{r}/train/loss" for r in tunes],
                                       name="fine-tune loss (timeline train_step)"))
    for r in (r for r in roots if r.startswith("evaluate")):
        views = sorted({"/".join(p.split("/")[:4]) for p in paths if p.startswith(f"/{r}/trial_") and "/action" not in p})
        tabs.append(rrb.Horizontal(*[rrb.Spatial2DView(origin=v) for v in views[:2]],
                                   rrb.BarChartView(origin=f"/{r}/per_trial/progress", name="progress per trial"),
                                   name=f"{r} (timeline rollout_step)"))
    docs = [rrb.TextDocumentView(origin=p, name=p.split("/")[1]) for p in paths if p.endswith("/summary")]
    if docs:
        tabs.append(rrb.Tabs(*docs, name="summaries"))
    columns = [rrb.Vertical(*views) for views in (left, middle) if views]
    right = hits[:1] + ([rrb.Tabs(*tabs)] if tabs else [])
    if right:
        columns.append(rrb.Vertical(*right))
    return rrb.Blueprint(rrb.Horizontal(*columns), rrb.TimePanel(timeline="frame", state="collapsed"),
                         collapse_panels=True)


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
