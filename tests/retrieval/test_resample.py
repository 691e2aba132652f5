"""Arc-length resampling of paths, against a per-path np.interp reference."""
from __future__ import annotations

import numpy as np

from pipeline.retrieval import synthetic as S
from pipeline.retrieval.resample import resample
from pipeline.stages import index as I
from pipeline.stages import retrieve as R
from schemas.artefact import Artefact


def _reference(steps: np.ndarray, step: float):
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(steps, 0)])
    s = np.concatenate([[0.0], np.cumsum(np.linalg.norm(steps, axis=1))])
    m = max(int(np.floor(s[-1] / step)), 1)
    t = np.minimum(np.arange(m + 1) * step, s[-1])
    t[-1] = s[-1]
    pts = np.stack([np.interp(t, s, xy[:, k]) for k in range(2)], 1)
    return np.diff(pts, axis=0), np.clip(np.searchsorted(s, t[:-1], side="right") - 1, 0, len(steps) - 1)


def test_matches_reference_including_pauses_and_empty_paths():
    rng = np.random.default_rng(0)
    paths = [rng.normal(0, 0.01, (int(n), 2)) for n in (5, 1, 12, 0, 30, 3)]
    paths[2][3:6] = 0.0  # a pause
    rel = np.concatenate(paths)
    off = np.concatenate([[0], np.cumsum([len(p) for p in paths])])
    r2, lo2, hi2, frame_of = resample(rel, off[:-1], off[1:], 0.01)
    for i, p in enumerate(paths):
        if len(p) == 0:
            assert hi2[i] == lo2[i]
            continue
        want, fo = _reference(p, 0.01)
        np.testing.assert_allclose(r2[lo2[i]:hi2[i]], want, atol=1e-6)
        assert frame_of[lo2[i]:hi2[i], 0].tolist() == fo.tolist()
        assert frame_of[hi2[i] - 1, 1] == len(p) and (frame_of[:, 1] > frame_of[:, 0]).all()
        np.testing.assert_allclose(r2[lo2[i]:hi2[i]].sum(0), p.sum(0), atol=1e-6)  # same displacement


def test_resampled_self_match_returns_its_window():
    rng = np.random.default_rng(1)
    plays = {f"p{i}": S.play_log(rng, 10) for i in range(3)}
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": p[0], "embed": p[1]}) for lid, p in plays.items()}
    index = I.in_memory(parts)
    paths, embed = plays["p1"][0], plays["p1"][1]
    a, b = paths.arrays["bounds"][4]
    o0, o1 = paths.arrays["offsets"][4:6]
    demo = {"paths": Artefact("paths", 1, {"rel_xy": paths.arrays["rel_xy"][o0:o1], "offsets": np.array([0, o1 - o0]),
                                           "bounds": np.array([[0, b - a]])}, {}),
            "embed": Artefact("embedding", 1, {"emb": embed.arrays["emb"][a:b]}, {}), "index": index, "parts": parts}
    out = R.run(R.RetrieveParams(method="hand_no_vf", k=3, resample_step=0.01), demo)
    assert out.arrays["cost"][0] < 1e-5
    assert out.meta["log_ids"][out.arrays["log_index"][0]] == "p1" and out.arrays["window"][0].tolist() == [a, b]


def test_paths_resampled_at_index_time_retrieve_what_query_time_resampling_does():
    rng = np.random.default_rng(7)
    plays = {f"p{i}": S.play_log(rng, 20) for i in range(6)}
    demo = S.hand_demo(rng, (2, 0, 1))
    q = {"paths": demo[0], "embed": demo[1], "segment": demo[2]}
    out = {}
    for step in (0.02, 0.0):  # rs_* stored in the parts, or resampled by the query itself
        parts = {lid: I.run_part(I.IndexPartParams(resample_step=step), {"paths": p[0], "embed": p[1]})
                 for lid, p in plays.items()}
        out[step] = R.run(R.RetrieveParams(resample_step=0.02, m=40, warp_y_scale=(0.6, 1.0)),
                          {**q, "index": I.in_memory(parts), "parts": parts}).arrays
    for name in ("segment", "window", "cost", "query", "weight"):
        np.testing.assert_array_equal(out[0.02][name], out[0.0][name], err_msg=name)
