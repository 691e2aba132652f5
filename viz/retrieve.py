"""Rerun recording of retrieve: the hand demo's sub-trajectory paths beside their top matches.

Paths are drawn integrated from the relative steps (normalised image units, y down, each path
starting at the origin). View ``hand`` shows every hand sub-trajectory; each ``match/<rank>``
view overlays the matched play window (orange) on the hand sub-trajectory it matched (blue).
A bar chart holds the weights of the retrieved set, a table lists log, window, cost, weight.
"""
from __future__ import annotations

import numpy as np

from viz import RECORDERS

N_SHOWN = 8  # matches drawn, best first
HAND_RGB, PLAY_RGB = (60, 120, 230), (240, 140, 30)


def _strip(rel: np.ndarray) -> np.ndarray:
    """(n, 2) relative steps -> (n + 1, 2) positions from the origin."""
    return np.concatenate([np.zeros((1, 2)), np.cumsum(np.asarray(rel, np.float64), 0)]).astype(np.float32)


def _window_rel(index, seg: int, window: tuple[int, int]) -> np.ndarray:
    a, b = index.path_offsets[seg], index.path_offsets[seg + 1]
    fs = int(index.bounds[seg, 0])
    lo, hi = window[0] - fs, window[1] - fs - 1  # frames [lo, hi] -> steps [lo, hi)
    return index.rel_xy[a:b][max(lo, 0) : max(hi, lo)]


@RECORDERS.register("retrieve")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    from pipeline.retrieval.index import open_index
    from pipeline.retrieval.methods import Demo

    index = open_index(inputs["index"], inputs["parts"])  # the view the stage just opened
    demo = Demo.of(inputs["paths"], inputs["embed"])
    a = output.arrays
    for q, rel in enumerate(demo.rel):
        stream.log(f"hand/query_{q}", rr.LineStrips2D([_strip(rel)], colors=[HAND_RGB], radii=[0.002],
                                                      labels=[f"hand sub-trajectory {q}"]), static=True)
    views = [rrb.Spatial2DView(origin=stream.path("hand"), name="hand demo paths")]
    rows = ["| rank | query | play log | window [start, end) | cost | weight |", "|---|---|---|---|---|---|"]
    for r in range(len(a["cost"])):
        lid = output.meta["log_ids"][int(a["log_index"][r])]
        win = tuple(int(v) for v in a["window"][r])
        q = int(a["query"][r])
        rows.append(f"| {r} | {q} | {lid[:10]} | {list(win)} | {a['cost'][r]:.4f} | {a['weight'][r]:.3f} |")
        if r < N_SHOWN and "segment" in a:
            play = _strip(_window_rel(index, int(a["segment"][r]), win))
            hand = _strip(demo.rel[q]) if q < len(demo.rel) else np.zeros((1, 2), np.float32)
            stream.log(f"match/{r}", rr.LineStrips2D([hand, play], colors=[HAND_RGB, PLAY_RGB], radii=[0.002, 0.002],
                                                     labels=[f"hand q{q}", f"play {lid[:8]} {list(win)}"]), static=True)
            views.append(rrb.Spatial2DView(origin=stream.path(f"match/{r}"), name=f"#{r} cost {a['cost'][r]:.3f}"))
    stream.log("weights", rr.BarChart(np.asarray(a["weight"], np.float64)), static=True)
    text = (f"# retrieve ({output.meta.get('method')})\n\nk={output.meta.get('k')}, m={output.meta.get('m')}, "
            f"candidates scored: {output.meta.get('n_candidates')}\n\nweights: {output.meta.get('weights')}\n\n"
            + "\n".join(rows))
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Horizontal(rrb.Grid(*views), rrb.Vertical(rrb.BarChartView(origin=stream.path("weights")),
                                                                       rrb.TextDocumentView(origin=stream.path("summary")))),
                         collapse_panels=True)
