"""Rerun recording of index_part: one play log's segment paths (drawing shared with viz/index.py)."""
from __future__ import annotations

from viz import RECORDERS
from viz.index import record_paths


@RECORDERS.register("index_part")
def record(rr, stream, params, inputs, output):
    a, m = output.arrays, output.meta
    lines = [f"segments: {m.get('n_segments')}", f"transitions: {len(a['rel_xy'])}",
             f"frames: {len(a['frame_emb'])}", f"embedding dim: {m.get('dim')}", f"digest: {m.get('digest', '')[:16]}"]
    return record_paths(rr, stream, a["rel_xy"], a["path_offsets"], "index part", lines)
