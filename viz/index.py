"""Rerun recording of index / index_part: a sample of play segment paths and the index sizes."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS

N_SHOWN = 200  # segment paths drawn (evenly spaced over the index)


def record_paths(rr, stream, rel_xy: np.ndarray, offsets: np.ndarray, title: str, lines: list[str]):
    import rerun.blueprint as rrb

    n = len(offsets) - 1
    pick = np.unique(np.linspace(0, n - 1, min(n, N_SHOWN)).astype(int)) if n else []
    strips = [np.concatenate([np.zeros((1, 2)), np.cumsum(rel_xy[offsets[s]:offsets[s + 1]], 0)]).astype(np.float32)
              for s in pick]
    if strips:
        stream.log("paths", rr.LineStrips2D(strips, radii=[0.001]), static=True)
    stream.log("summary", rr.TextDocument(f"# {title}\n\n" + "\n".join(f"- {x}" for x in lines),
                                          media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.Spatial2DView(origin=stream.path("paths"), name="segment paths (from origin)"),
                                        rrb.TextDocumentView(origin=stream.path("summary"))), collapse_panels=True)


@RECORDERS.register("index")
def record(rr, stream, params, inputs, output):
    a, m = output.arrays, output.meta
    lines = [f"play logs: {len(m['log_ids'])}", f"segments: {m.get('n_segments')}",
             f"transitions: {m.get('n_transitions')}", f"embedding dim: {m.get('dim')}",
             f"frames (STRAP): {len(a['frame_emb'])}"]
    return record_paths(rr, stream, a["rel_xy"], a["path_offsets"], "retrieval index", lines)
