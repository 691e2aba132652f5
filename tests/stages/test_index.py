"""index_part / index: packing, incremental growth through the runner, bad inputs."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.executors import LocalExecutor
from pipeline.retrieval import synthetic as S
from pipeline.retrieval.index import IndexInputError, IndexView
from pipeline.stages import index as I
from schemas.artefact import Artefact


def _part(seed: int, n: int = 5):
    paths, embed, _, _ = S.play_log(np.random.default_rng(seed), n)
    return paths, embed, I.run_part(I.IndexPartParams(), {"paths": paths, "embed": embed})


def test_view_concatenates_parts_in_log_id_order():
    (_, _, a1), (p2, e2, a2) = _part(1), _part(2, 3)
    idx = I.in_memory({"bbb": a2, "aaa": a1})
    assert idx.meta["log_ids"] == ["aaa", "bbb"] and idx.arrays == {}  # a manifest: no part's bytes
    v = IndexView.of(idx, {"bbb": a2, "aaa": a1})
    assert v.log_ids == ["aaa", "bbb"] and v.n_segments == 8
    assert v.log_index.tolist() == [0] * 5 + [1] * 3
    s = 6  # second segment of log "bbb"
    lo, hi = v.path_offsets[s], v.path_offsets[s + 1]
    o = p2.arrays["offsets"]
    np.testing.assert_array_equal(v.rel_xy[lo:hi], p2.arrays["rel_xy"][o[1]:o[2]])
    a, b = p2.arrays["bounds"][1]
    np.testing.assert_array_equal(v.emb_first[s], e2.arrays["emb"][a])
    np.testing.assert_array_equal(v.emb_last[s], e2.arrays["emb"][b - 1])  # end exclusive
    flo, fhi = v.frame_rows(np.array([s]))
    np.testing.assert_array_equal(v.frame_emb[flo[0]:fhi[0]], e2.arrays["emb"][a:b])
    Artefact.from_bytes(idx.to_bytes())  # storable
    with pytest.raises(IndexInputError, match="no index part"):
        IndexView.of(idx, {"aaa": a1})


def test_index_time_resampling_equals_query_time_resampling():
    from pipeline.retrieval.resample import resample

    parts = {f"p{i}": _part(10 + i, 6)[2] for i in range(3)}
    v = IndexView(parts)
    assert v.resample_step == I.IndexPartParams().resample_step > 0
    segs = np.arange(v.n_segments)
    rel, lo, hi, frame_of = resample(v.rel_xy, v.path_offsets[segs], v.path_offsets[segs + 1], v.resample_step)
    np.testing.assert_array_equal(v.rs_xy, rel)
    np.testing.assert_array_equal(v.rs_offsets, np.concatenate([[0], hi]))
    np.testing.assert_array_equal(v.rs_frame_of, frame_of)
    raw = {k: I.run_part(I.IndexPartParams(resample_step=0.0), {"paths": p, "embed": e})
           for k, (p, e, _) in {f"p{i}": _part(10 + i, 6) for i in range(3)}.items()}
    assert IndexView(raw).rs_xy is None and "rs_xy" not in raw["p0"].arrays


def test_adding_a_play_log_runs_one_part(tmp_path):
    from pipeline.project import load_project
    from pipeline.runner import run
    from stores import open_store
    from tests.stages import retrieval_toys as T

    play = tmp_path / "play"
    play.mkdir()
    for i in range(3):
        (play / f"log_{i}.mcap").write_bytes(f"play log {i}".encode())
    cfg = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false"])
    store = open_store(str(tmp_path / "store"))
    first = run(store, cfg, [], executor=LocalExecutor(jobs=1), echo=lambda m: None, graph=T.GRAPH)
    assert [o.state for o in first.out["index_part"].values()] == ["ran"] * 3
    (play / "log_3.mcap").write_bytes(b"play log 3")
    second = run(store, cfg, [], executor=LocalExecutor(jobs=1), echo=lambda m: None, graph=T.GRAPH)
    states = sorted(o.state for o in second.out["index_part"].values())
    assert states == ["done", "done", "done", "ran"]
    idx = Artefact.from_bytes(store.get(second.out["index"]["dataset"].output))
    parts = {lid: Artefact.from_bytes(store.get(o.output)) for lid, o in second.out["index_part"].items()}
    assert len(idx.meta["log_ids"]) == 4 and IndexView.of(idx, parts).n_segments == 24
    assert idx.meta["parts"] == {lid: o.output for lid, o in second.out["index_part"].items()}


def test_bad_inputs_name_the_problem():
    paths, embed, _ = _part(3)
    short = Artefact("embedding", 1, {"emb": embed.arrays["emb"][:5]}, {})
    with pytest.raises(IndexInputError, match="does not cover"):
        I.run_part(I.IndexPartParams(), {"paths": paths, "embed": short})
    bad = Artefact("paths", 1, {**paths.arrays, "offsets": paths.arrays["offsets"][:-1]}, {})
    with pytest.raises(IndexInputError, match="offsets"):
        I.run_part(I.IndexPartParams(), {"paths": bad, "embed": embed})
    nan = Artefact("paths", 1, {**paths.arrays, "rel_xy": paths.arrays["rel_xy"] * np.nan}, {})
    with pytest.raises(IndexInputError, match="NaN"):
        I.run_part(I.IndexPartParams(), {"paths": nan, "embed": embed})
    with pytest.raises(IndexInputError, match="no play logs"):
        I.run(I.IndexParams(), {"parts": {}})
    with pytest.raises(IndexInputError, match="no play logs"):
        IndexView({})
    other = _part(4)[2]
    other.arrays["frame_emb"] = np.zeros((3, 7), np.float32)
    with pytest.raises(IndexInputError, match="different widths"):
        IndexView({"a": _part(5)[2], "b": other})
