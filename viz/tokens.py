"""Rerun recording of tokens: how much each observation token changes from frame to frame.

One time series per token group -- each view's appearance tokens, its colour-keypoint token, its
keypoint token, and the proprio token -- on the log's ``frame`` timeline: the L2 distance of the
group's tokens from the previous frame's. A spike is the frozen encoder seeing something move; a
flat line where the arm moves is a part of the view the base does not look at.
"""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


def token_groups(n_obs: int, cameras: list[str], appearance: int) -> list[tuple[str, slice]]:
    """Token index ranges of the obs layout (pipeline/policy/model.py ChunkPolicy.obs_from_features)."""
    per_view = (n_obs - 1) // max(len(cameras), 1)
    out = []
    for i, cam in enumerate(cameras):
        o = i * per_view
        out.append((f"{cam}/appearance", slice(o, o + appearance)))
        if per_view - appearance == 2:
            out.append((f"{cam}/colour_keypoints", slice(o + appearance, o + appearance + 1)))
        out.append((f"{cam}/keypoints", slice(o + per_view - 1, o + per_view)))
    return out + [("proprio", slice(n_obs - 1, n_obs))]


@RECORDERS.register("tokens")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    obs = output.arrays["obs"].astype(np.float64)  # (T, T_obs, D)
    cfg = inputs["base"].meta["config"] if "base" in inputs else {}
    cams, app = list(cfg.get("cameras", ["view"])), int(cfg.get("tokens_per_view", 1))
    times = rr.TimeColumn("frame", sequence=np.arange(1, len(obs)))
    for name, sl in token_groups(obs.shape[1], cams, app):
        step = np.linalg.norm(np.diff(obs[:, sl], axis=0).reshape(len(obs) - 1, -1), axis=1)  # (T-1,)
        stream.send_columns(f"change/{name}", indexes=[times], columns=rr.Scalars.columns(scalars=step))
    m = output.meta
    text = (f"# tokens\n\n{len(obs)} frames x {m['n_obs_tokens']} tokens x {m['d_model']} dims, from base "
            f"{m['base_digest'][:12]} ({m['threads']} thread(s)). Every adapter fine-tune on this base reads "
            "its windows of this log from here.")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.Vertical(rrb.TimeSeriesView(origin=stream.path("change"), name="token change per frame"),
                                      rrb.TextDocumentView(origin=stream.path("summary"), name="tokens")),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
