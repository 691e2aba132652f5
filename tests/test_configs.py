"""Every shipped config loads, and each of its [stages.X] tables builds X's params (no typo or bad
value waits for a long run to fail); the configs that extend another differ from it where they say."""
from __future__ import annotations

import copy
from pathlib import Path

import pytest

from dags.graph import GRAPH, load_stage
from pipeline.config import build, load_config_file
from pipeline.project import load_project
from sim.seeds import split_of

CONFIGS = sorted((Path(__file__).resolve().parents[1] / "configs").glob("*.toml"))
STAGE_OF = {n.stage: n for n in GRAPH}


@pytest.mark.parametrize("path", CONFIGS, ids=[p.stem for p in CONFIGS])
def test_config_loads_and_its_stage_params_build(path):
    cfg = load_project(str(path))
    assert cfg.stages, path  # every shipped config sets some stage
    for name, table in cfg.stages.items():
        assert name in STAGE_OF, f"{path.name}: [stages.{name}] names no stage"
        build(load_stage(STAGE_OF[name]).params, table, f"stages.{name}")


def _resolved(stem: str) -> dict:
    """configs/STEM.toml with its extends chain merged in (the mapping `build` turns into a ProjectConfig)."""
    return load_config_file(next(p for p in CONFIGS if p.stem == stem))


def _without(d: dict, *dotted: str) -> dict:
    """``d`` less the named keys ("sim.demo_seed"), leaving tables emptied by that in place."""
    out = copy.deepcopy(d)
    for key in dotted:
        *path, last = key.split(".")
        node = out
        for part in path:
            node = node[part]
        del node[last]
    return out


# configs/demo.toml fully resolved: what `make demo` and a bare `hand` run. The run keys of the demo
# store hang on these values; a change here is a change of every cached result that reads them.
DEMO = {
    "dataset": {"play": ["data/play"], "demo": ["data/hand"], "probe": ["data/probe"]},
    "sim": {"episodes": 80, "demo_seed": 5000, "probe_seeds": [5000, 5001, 5002]},
    "stages": {"point": {"hand_offset_px": [-1.33, -0.39]},
               "retrieve": {"first_weight": 0.0, "m": 1000, "rerank": 0.35, "warp_y_scale": [0.6, 1.0, 1.6],
                            "warp_penalty": 0.3, "contact_weight": 1.0, "touch_weight": 8.0, "tip_gate": 0.2},
               "pretrain": {"steps": 1500}},
    "run": {"methods": ["hand", "no_vf", "uniform", "strap"]},
}


def test_demo_resolves_to_its_pinned_settings():
    assert _resolved("demo") == DEMO


def test_dev_is_the_demo_but_for_its_seeds_and_folders():
    """configs/dev.toml is where the demo's settings are chosen: the same settings (the quick run's
    shorter pretraining included) on dev demo seeds, in its own folders."""
    keys = ("dataset.demo", "dataset.probe", "sim.demo_seed", "sim.probe_seeds")
    dev = _resolved("dev")
    assert _without(dev, *keys) == _without(DEMO, *keys)
    assert dev["dataset"] == {"play": ["data/play"], "demo": ["data/dev_hand"], "probe": ["data/dev_probe"]}
    assert dev["sim"]["demo_seed"] == 1000 and dev["sim"]["probe_seeds"] == [1000, 1001, 1002, 1003, 1004, 1005]
    assert all(split_of(s) == "dev" for s in dev["sim"]["probe_seeds"])
    assert all(split_of(s) == "test" for s in DEMO["sim"]["probe_seeds"])


def test_dev_and_test_benchmarks_differ_only_in_their_seeds():
    keys = ("dataset.demo", "sim.demo_seed", "sim.demo_seeds", "stages.evaluate.seed")
    dev, test = _resolved("dev_benchmark"), _resolved("benchmark")
    assert _without(dev, *keys) == _without(test, *keys)
    assert (test["run"]["bases"], test["run"]["policy_seeds"]) == (3, 1)  # pooled over bases (issue 26)
    assert dev["stages"]["evaluate"]["seed"] == 10_000 and test["stages"]["evaluate"]["seed"] == 50_000
    assert dev["sim"]["demo_seeds"] == [1000, 1001, 1002] and test["sim"]["demo_seeds"] == [5000, 5001, 5002]
    assert split_of(dev["stages"]["evaluate"]["seed"], "eval") == "dev"
    assert split_of(test["stages"]["evaluate"]["seed"], "eval") == "test"


def test_the_benchmark_shares_the_demos_play_data_and_settings_but_not_its_quick_pretraining():
    bench = _resolved("benchmark")
    assert bench["dataset"]["play"] == DEMO["dataset"]["play"] and bench["sim"]["episodes"] == DEMO["sim"]["episodes"]
    assert bench["stages"]["point"] == DEMO["stages"]["point"] and bench["stages"]["retrieve"] == DEMO["stages"]["retrieve"]
    assert bench["dataset"]["demo"] == ["data/bench/hand"] and bench["dataset"]["probe"] == []
    for s in ("benchmark", "dev_benchmark"):  # the full default budget (3000 steps)
        assert "pretrain" not in _resolved(s)["stages"] and "methods" not in _resolved(s)["run"]
    assert _resolved("dev")["stages"]["pretrain"]["steps"] < 3000


def test_affordances_is_the_demo_in_the_grouped_world_on_dev_seeds_and_its_own_folders():
    """configs/affordances.toml (issue 26): the demo's settings in the affordances world, for tuning
    (dev demo seeds), in folders of its own so that no kitchen log or run key moves."""
    from sim.dataset import SimConfig
    from sim.tasks import GROUPED_TASKS

    aff = _resolved("affordances")
    own = ("stages.trainset", "stages.retrieve.moved_weight", "stages.goal_vote", "stages.goal")
    assert _without(aff, "dataset", "sim", "run", *own) == _without(DEMO, "dataset", "sim", "run")
    # chosen on its dev seeds (docs/findings/affordances.md)
    assert aff["stages"]["trainset"] == {"span": "segment", "top": 10}
    assert aff["stages"]["retrieve"] == {**DEMO["stages"]["retrieve"], "moved_weight": 2048.0}
    assert aff["stages"]["goal_vote"] == {"missing": "anchor"}
    assert aff["stages"]["goal"] == {"colour": "left"}
    assert aff["run"] == {**DEMO["run"], "methods": ["hand", "strap"]}  # the policy question: HAND against STRAP
    assert aff["dataset"] == {"play": ["data/aff_play"], "demo": ["data/aff_hand"], "probe": ["data/aff_probe"]}
    assert not {f for v in aff["dataset"].values() for f in v} & {f for v in DEMO["dataset"].values() for f in v}
    c = build(SimConfig, aff["sim"], "sim")
    assert c.world == "affordances" and c.episodes >= 80 and c.cook_subtasks == 0
    assert set(c.demo_tasks) == set(c.probe_tasks) == set(GROUPED_TASKS)
    assert all(split_of(s) == "dev" for s in (c.demo_seed, *c.probe_seeds))
    smoke = build(SimConfig, _resolved("smoke_affordances")["sim"], "sim")
    assert smoke.world == "affordances" and set(smoke.demo_tasks) == set(GROUPED_TASKS)


def test_the_affordances_benchmark_is_its_dev_config_on_test_seeds_over_three_bases():
    """configs/benchmark_affordances.toml (issue 26): configs/affordances.toml's settings, chosen on dev
    seeds, with test demo and eval seeds only, pooled over three pretraining seeds."""
    from sim.seeds import split_of

    dev, test = _resolved("affordances"), _resolved("benchmark_affordances")
    assert _without(test, "dataset", "run", "sim.demo_seed", "sim.demo_seeds", "sim.probe_tasks", "stages.evaluate") == \
        _without(dev, "dataset", "run", "sim.demo_seed", "sim.probe_tasks")
    assert test["sim"]["demo_seeds"] == [5000, 5001, 5002]  # three demos per task: one cannot decide a row
    assert all(split_of(s) == "test" for s in test["sim"]["demo_seeds"])
    assert split_of(test["sim"]["demo_seed"]) == "test" and split_of(test["stages"]["evaluate"]["seed"], "eval") == "test"
    assert test["run"]["bases"] == 3 and test["run"]["methods"] == dev["run"]["methods"]
    assert test["dataset"]["play"] == dev["dataset"]["play"] and test["dataset"]["probe"] == []
    assert test["stages"]["trainset"] == dev["stages"]["trainset"]  # the dev-chosen windows
