"""Rerun recording of index (its manifest) and the path drawing index_part shares."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS

N_SHOWN = 200  # segment paths drawn (evenly spaced), parts listed in the index manifest


def _summary(rr, stream, title: str, lines: list[str]) -> None:
    stream.log("summary", rr.TextDocument(f"# {title}\n\n" + "\n".join(f"- {x}" for x in lines),
                                          media_type=rr.MediaType.MARKDOWN), static=True)


def record_paths(rr, stream, rel_xy: np.ndarray, offsets: np.ndarray, title: str, lines: list[str]):
    import rerun.blueprint as rrb

    n = len(offsets) - 1
    pick = np.unique(np.linspace(0, n - 1, min(n, N_SHOWN)).astype(int)) if n else []
    strips = [np.concatenate([np.zeros((1, 2)), np.cumsum(rel_xy[offsets[s]:offsets[s + 1]], 0)]).astype(np.float32)
              for s in pick]
    if strips:
        stream.log("paths", rr.LineStrips2D(strips, radii=[0.001]), static=True)
    _summary(rr, stream, title, lines)
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin=stream.path("paths"), name="segment paths (from origin)"),
                                        rrb.TextDocumentView(origin=stream.path("summary"))), collapse_panels=True)


@RECORDERS.register("index")
def record(rr, stream, params, inputs, output):
    """The manifest as text: the parts are not loaded for this stage (dags/graph.py); each part's
    recording (viz/index_part.py) draws its paths."""
    import rerun.blueprint as rrb

    m = output.meta
    lines = [f"play logs: {m.get('n_logs', len(m['log_ids']))}", "parts (log id -> index_part object id):"]
    lines += [f"`{lid[:12]}` -> `{str(oid)[:12]}`" for lid, oid in list(m["parts"].items())[:N_SHOWN]]
    _summary(rr, stream, "retrieval index", lines)
    return rrb.Blueprint(rrb.TextDocumentView(origin=stream.path("summary")), collapse_panels=True)
