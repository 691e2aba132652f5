"""Every shipped config loads, and each of its [stages.X] tables builds X's params (no typo or bad
value waits for a long run to fail)."""
from __future__ import annotations

from pathlib import Path

import pytest

from dags.graph import GRAPH, load_stage
from pipeline.config import build
from pipeline.project import load_project

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))
STAGE_OF = {n.stage: n for n in GRAPH}


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_config_loads_and_its_stage_params_build(path):
    cfg = load_project(str(path))
    assert cfg.stages, path  # every shipped config sets some stage
    for name, table in cfg.stages.items():
        assert name in STAGE_OF, f"{path.name}: [stages.{name}] names no stage"
        build(load_stage(STAGE_OF[name]).params, table, f"stages.{name}")


def test_dev_and_test_benchmarks_differ_only_in_their_seeds():
    dev, test = (load_project(str(next(p for p in CONFIGS if p.stem == s))) for s in ("dev_benchmark", "benchmark"))
    assert dev.stages["retrieve"] == test.stages["retrieve"] and dev.stages["point"] == test.stages["point"]
    assert dev.stages["evaluate"]["seed"] == 10_000 and test.stages["evaluate"]["seed"] == 50_000
    assert dev.sim["demo_seeds"] == [1000, 1001, 1002] and test.sim["demo_seeds"] == [5000, 5001, 5002]


def test_dev_is_the_demos_twin_but_for_its_seeds():
    """configs/dev.toml is where the demo's settings are chosen: the same stage settings (the quick
    run's shorter pretraining included), other seeds; the benchmarks pretrain with the default budget."""
    dev, demo = (load_project(str(next(p for p in CONFIGS if p.stem == s))) for s in ("dev", "demo"))
    assert dev.stages == demo.stages and demo.stages["pretrain"]["steps"] < 3000 and dev.run == demo.run
    assert dev.sim["probe_seeds"] != demo.sim["probe_seeds"]
    for s in ("benchmark", "dev_benchmark"):
        assert "pretrain" not in load_project(str(next(p for p in CONFIGS if p.stem == s))).stages
