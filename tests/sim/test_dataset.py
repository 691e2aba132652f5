"""ensure_demo_data is idempotent and validates its config; `hand sim` commands work end to end."""
from __future__ import annotations

import pytest

from pipeline.errors import ConfigError
from sim.dataset import demo_name, ensure_demo_data, play_name

TINY = {"episodes": 2, "steps_per_episode": 12, "image_size": 16, "demo_tasks": ["press_button"],
        "probe_tasks": ["press_button"], "probe_shifts_deg": [10.0], "probe_axes": ["yaw"], "cook_subtasks": 1}


def test_generates_missing_logs_once(tmp_path):
    play, demo, probe = tmp_path / "play", tmp_path / "demo", tmp_path / "probe"
    ticks: list[tuple[int, int]] = []
    s = ensure_demo_data(TINY, play, demo, probe, jobs=2, progress=lambda done, total: ticks.append((done, total)))
    assert ticks == [(i, 6) for i in range(1, 7)]  # 2 play + 2 demos + 2 probes, one tick each
    assert s["play"]["generated"] == 2 and s["play"]["generated_steps"] == 24
    assert sorted(p.name for p in play.glob("*.mcap")) == [play_name(0, 0), play_name(0, 1)]
    assert sorted(p.name for p in demo.glob("*.mcap")) == sorted(
        [demo_name("press_button", 1000), demo_name("cook", 1000, n_subtasks=1)])
    assert sorted(p.name for p in probe.glob("*.mcap")) == sorted(
        [demo_name("press_button", 1000, 10.0, "yaw"), demo_name("press_button", 1000, ood=True)])
    assert all(all(v.values()) for v in s["demo"]["success"].values())
    before = {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*.mcap")}
    again = ensure_demo_data(TINY, play, demo, probe, jobs=2)
    assert again["play"]["generated"] == again["demo"]["generated"] == again["probe"]["generated"] == 0
    assert {p: p.stat().st_mtime_ns for p in tmp_path.rglob("*.mcap")} == before
    more = ensure_demo_data({**TINY, "episodes": 3}, play, None, None, jobs=1)  # only the new episode
    assert more["play"]["generated"] == 1 and "demo" not in more


def test_summary_table(tmp_path):
    from pipeline.cli.output import sim_table

    s = ensure_demo_data({**TINY, "probe_tasks": []}, tmp_path / "play", tmp_path / "demo", None, jobs=2)
    lines = sim_table(s).splitlines()
    assert lines[0].split() == ["role", "folder", "logs", "new", "new", "steps", "tasks", "done"]
    assert lines[1].split() == ["play", str(tmp_path / "play"), "2", "2", "24", "-"]
    demo = lines[2].split()
    assert demo[:4] == ["demo", str(tmp_path / "demo"), "2", "2"] and demo[-1] == "2/2"
    assert len(lines) == 3 and max(map(len, lines)) < 160  # short: no probe row, no JSON


def test_bad_configs_are_errors(tmp_path):
    with pytest.raises(ConfigError, match="unknown key"):
        ensure_demo_data({"episode": 3}, tmp_path / "a", None, None)
    with pytest.raises(ConfigError, match="steps_per_episode must be >= 10"):
        ensure_demo_data({"steps_per_episode": 2}, tmp_path / "a", None, None)
    with pytest.raises(ConfigError, match="unknown"):
        ensure_demo_data({"demo_tasks": ["fly"]}, tmp_path / "a", None, None)
    ensure_demo_data({**TINY, "episodes": 1}, tmp_path / "b", None, None, jobs=1)
    with pytest.raises(ConfigError, match="other settings"):  # never mix logs of different settings
        ensure_demo_data({**TINY, "episodes": 1, "steps_per_episode": 20}, tmp_path / "b", None, None)


def test_cli_play_and_hand_demo(tmp_path):
    from pipeline.cli.main import main

    out = tmp_path / "p"
    assert main(["sim", "play", "--episodes", "2", "--steps", "10", "--image-size", "16", "--jobs", "2",
                 "--out", str(out)]) == 0
    assert len(list(out.glob("*.mcap"))) == 2
    again = tmp_path / "p1"  # the same seeds in one process: byte-identical logs (same log ids, same cache keys)
    assert main(["sim", "play", "--episodes", "2", "--steps", "10", "--image-size", "16", "--jobs", "1",
                 "--out", str(again)]) == 0
    assert [p.read_bytes() for p in sorted(out.glob("*.mcap"))] == [p.read_bytes() for p in sorted(again.glob("*.mcap"))]
    assert main(["sim", "hand-demo", "--task", "cook", "--subtasks", "1", "--camera-shift", "10", "--axis", "pitch",
                 "--ood", "--image-size", "16", "--out", str(tmp_path / "h")]) == 0
    assert [p.name for p in (tmp_path / "h").glob("*.mcap")] == [demo_name("cook", 1000, 10, "pitch", True, 1)]
    assert main(["sim", "hand-demo", "--task", "press_button", "--subtasks", "2", "--out", str(tmp_path)]) == 2
    assert main(["sim", "hand-demo", "--task", "fly", "--out", str(tmp_path)]) == 2
    assert main(["sim", "play", "--episodes", "0", "--out", str(out)]) == 2


def test_plan_gives_every_probe_seed_its_demos_and_the_split_its_ood_scene(tmp_path):
    from pipeline.config import build
    from sim.dataset import SimConfig, plan

    c = build(SimConfig, {**TINY, "demo_seed": 5000, "probe_seeds": [5000, 5001], "probe_tasks": ["press_button"]}, "sim")
    jobs = plan(c, tmp_path / "play", tmp_path / "demo", tmp_path / "probe")
    probes = {p.name: kw for kind, kw, p in jobs if p.parent.name == "probe"}
    # seed 5000's standard demo is in the demo folder; 5001 gets its standard demo and cook as probes
    assert demo_name("press_button", 5000) not in probes and demo_name("press_button", 5001) in probes
    assert demo_name("cook", 5001, n_subtasks=1) in probes
    assert probes[demo_name("press_button", 5001, ood=2)]["ood"] == 2  # test seeds: the test OOD scene
    dev = build(SimConfig, {**TINY, "probe_seeds": [1000, 1001]}, "sim")
    names = {p.name for _, _, p in plan(dev, tmp_path / "a", tmp_path / "b", tmp_path / "c")}
    assert demo_name("press_button", 1001, ood=1) in names and not any("_ood2" in n for n in names)


def test_demo_seeds_put_several_demos_per_task_in_the_demo_folder(tmp_path):
    from pipeline.config import build
    from pipeline.errors import ConfigError
    from sim.dataset import SimConfig, plan

    c = build(SimConfig, {**TINY, "demo_seed": 5000, "demo_seeds": [5000, 5001], "probe_seeds": [5000, 5001],
                          "probe_tasks": ["press_button"]}, "sim")
    jobs = plan(c, tmp_path / "play", tmp_path / "demo", tmp_path / "probe")
    demos = {p.name for _, _, p in jobs if p.parent.name == "demo"}
    probes = {p.name for _, _, p in jobs if p.parent.name == "probe"}
    for s in (5000, 5001):
        assert demo_name("press_button", s) in demos and demo_name("cook", s, n_subtasks=1) in demos
        assert demo_name("press_button", s) not in probes  # not generated twice
    with pytest.raises(ConfigError, match="include demo_seed"):
        build(SimConfig, {**TINY, "demo_seed": 5000, "demo_seeds": [5001, 5002]}, "sim")


def test_rest_grip_is_a_folder_setting(tmp_path):
    from pipeline.cli.main import main as cli_main  # noqa: F401 - the CLI exposes it as --rest-grip
    from sim.dataset import SimConfig, plan

    assert plan(SimConfig(episodes=1, demo_tasks=(), cook_subtasks=0), tmp_path, tmp_path, tmp_path)[0][1].get(
        "rest_grip") is None  # the default's jobs read as they always did
    jobs = plan(SimConfig(episodes=1, demo_tasks=(), cook_subtasks=0, rest_grip="open"), tmp_path, tmp_path, tmp_path)
    assert jobs[0][1]["rest_grip"] == "open"
    with pytest.raises(ConfigError, match="rest_grip must be one of"):
        ensure_demo_data({"rest_grip": "shut"}, tmp_path / "a", None, None)
    ensure_demo_data({**TINY, "episodes": 1}, tmp_path / "b", None, None, jobs=1)
    with pytest.raises(ConfigError, match="other settings"):  # a folder holds one kind of play
        ensure_demo_data({**TINY, "episodes": 1, "rest_grip": "open"}, tmp_path / "b", None, None)
    with pytest.raises(ConfigError, match="other settings"):
        ensure_demo_data({**TINY, "episodes": 1, "pot_on_stove_frac": 0.5}, tmp_path / "b", None, None)


def test_pot_start_settings_are_kitchen_folder_settings(tmp_path):
    from sim.dataset import SimConfig, plan

    none = SimConfig(episodes=1, demo_tasks=(), cook_subtasks=0)
    assert none.play_options() == {} and "pot_on_stove_frac" not in plan(none, tmp_path, tmp_path, tmp_path)[0][1]
    half = SimConfig(episodes=1, demo_tasks=(), cook_subtasks=0, pot_on_stove_frac=0.5)
    assert plan(half, tmp_path, tmp_path, tmp_path)[0][1]["pot_on_stove_frac"] == 0.5
    with pytest.raises(ConfigError, match="must be in \\[0, 1\\]"):
        SimConfig(pot_on_stove_frac=2.0)
    with pytest.raises(ConfigError, match="pot_spread_m must be in"):
        SimConfig(pot_spread_m=0.5)
    assert SimConfig(pot_spread_m=0.06, pot_on_stove_frac=0.5).play_options() == {"pot_spread_m": 0.06,
                                                                                  "pot_on_stove_frac": 0.5}
    for key, value in (("pot_on_stove_frac", 0.05), ("pot_spread_m", 0.05), ("pot_colour", "teal")):
        with pytest.raises(ConfigError, match=f"sim.{key} is a kitchen play setting"):
            SimConfig(**{key: value}, world="affordances", demo_tasks=(), probe_tasks=(), cook_subtasks=0)
    assert SimConfig(pot_colour="teal").play_options() == {"pot_colour": "teal"}
    assert SimConfig(pot_colour="grey").play_options() == {}
    with pytest.raises(ConfigError, match="sim.pot_colour must be one of"):
        SimConfig(pot_colour="pink")
