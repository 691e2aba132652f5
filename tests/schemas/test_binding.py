"""Binding schemas: every stage's output is checked against its layout before it is stored."""
from __future__ import annotations

import numpy as np
import pytest

from dags.graph import GRAPH, load_stage
from pipeline.errors import StageError
from pipeline.runner import failed, run
from schemas.artefact import Artefact
from schemas.layouts import SCHEMAS, TRACK, Schema
from schemas.validate import check_artefact, problems
from stores.local import LocalStore
from tests.conftest import records
from tests.schemas.world import make_world


@pytest.fixture(scope="module")
def world(tmp_path_factory):
    root = tmp_path_factory.mktemp("world")
    cfg, play, hand = make_world(root)
    store = LocalStore(root / "store")
    plan = run(store, cfg, [], echo=lambda m: None)
    return store, cfg, plan


def test_every_stage_runs_and_its_output_matches_its_layout(world):
    store, _, plan = world
    assert [(o.node, o.error) for o in failed(plan)] == []
    ran = {r["node"]: r for r in records(store.root)}
    assert set(ran) == {n.name for n in GRAPH}  # every node of the graph, so every stage, ran and was stored
    for node in GRAPH:
        stage = load_stage(node)
        art = Artefact.from_bytes(store.get(ran[node.name]["objects"]["output"]))
        assert (art.schema, art.version) == (stage.schema.name, stage.schema.version)
        assert SCHEMAS[art.schema] is stage.schema  # stages return the constants of schemas/layouts.py
        assert problems(stage.schema, art.arrays, art.meta) == [], node.name


def _track(**meta_extra):
    meta = {k: "x" for k in TRACK.meta} | meta_extra
    return Artefact("track", TRACK.version, {"xy_px": np.zeros((5, 2), np.float32), "visible": np.ones(5, bool)}, meta)


def test_a_drifted_artefact_is_a_stage_error_naming_stage_field_and_version():
    check_artefact("track", TRACK, _track())
    with pytest.raises(StageError, match=r"stage 'track' output \(schema track v\d+.*meta key 'colour' is not in the layout"):
        check_artefact("track", TRACK, _track(colour=1))
    art = _track()
    del art.meta["n_lost"]
    with pytest.raises(StageError, match="meta key 'n_lost' is missing"):
        check_artefact("track", TRACK, art)
    art = _track()
    art.arrays["xy_px"] = np.zeros((5, 2), np.float64)
    with pytest.raises(StageError, match="array 'xy_px' has dtype float64, layout says float32"):
        check_artefact("track", TRACK, art)
    art.arrays["xy_px"] = np.zeros((5, 3), np.float32)
    with pytest.raises(StageError, match="array 'xy_px' axis 1 has size 3, layout says 2"):
        check_artefact("track", TRACK, art)
    art.arrays["xy_px"] = np.zeros(5, np.float32)
    with pytest.raises(StageError, match=r"array 'xy_px' has shape \(5,\) \(rank 1\)"):
        check_artefact("track", TRACK, art)
    with pytest.raises(StageError, match="the artefact says track v99"):
        check_artefact("track", TRACK, Artefact("track", 99, _track().arrays, _track().meta))


def test_patterns_and_optional_fields():
    s = Schema("toy", 1, {"frames/<camera>": "uint8 (T, H, W, 3) views", "t_ns": "int64 (T,) times",
                          "extra": "float32 (T,) (optional) sometimes"}, {"a": "needed", "b": "(optional) maybe"})
    ok = {"frames/left": np.zeros((2, 4, 4, 3), np.uint8), "frames/right": np.zeros((2, 4, 4, 3), np.uint8),
          "t_ns": np.zeros(2, np.int64)}
    assert problems(s, ok, {"a": 1}) == []
    assert problems(s, {**ok, "frames/left": np.zeros((2, 4, 4, 4), np.uint8)}, {"a": 1}) == [
        "array 'frames/left' axis 3 has size 4, layout says 3"]
    assert problems(s, {"t_ns": ok["t_ns"], "frames/a/b": ok["frames/left"]}, {"a": 1})[0].startswith(
        "array 'frames/a/b' is not in the layout")


DRIFT = Schema("toy", 1, {"bytes": "uint8 (N,) bytes"}, {})  # does not declare the meta "n" toy_read writes


def _register_drift():
    from pipeline.stage import STAGES, Stage
    from pipeline import toy_stages as toy

    if "toy_drift" not in STAGES:
        STAGES.add(Stage("toy_drift", 1, toy.ReadParams, DRIFT, toy._read))


_register_drift()


def test_the_runner_refuses_and_stores_nothing_for_a_drifted_output(tmp_path):
    from dags.nodes import In, Node
    from pipeline.project import load_project

    play = tmp_path / "play"
    play.mkdir()
    (play / "a.mcap").write_bytes(b"hello")
    cfg = load_project(None, [f"dataset.play=['{play}']", "dataset.demo=[]", "run.viz=false", "run.progress=false",
                              "run.jobs=1"])
    graph = (Node("read", "toy_drift", __name__, "log", (In("raw", "raw"),)),)
    store = LocalStore(tmp_path / "store")
    plan = run(store, cfg, [], echo=lambda m: None, graph=graph)
    (bad,) = failed(plan)
    assert "stage 'toy_drift' output (schema toy v1" in bad.error and "meta key 'n' is not in the layout" in bad.error
    assert records(store.root) == []
