"""The affordances world (sim/worlds.py): grouped tasks whose object does not decide the behaviour.

Each grouped primitive reaches its own detector and never its group siblings'; the grouped play
mix covers a group's behaviours about equally; hand demos perform the tasks and carry labels; the
world option is validated. The kitchen path is pinned in tests/sim/test_default_pinned.py.
"""
from __future__ import annotations

import collections

import numpy as np
import pytest

from pipeline.errors import ConfigError
from sim.env import KitchenEnv
from sim.operator import Expert
from sim.tasks import DETECTORS, GROUPED_TASKS, GROUPS, TASKS

SEEDS = range(50_000, 50_010)  # scripted success: >= 9 of these 10 per task
SIBLINGS = {t: [o for g in GROUPS.values() if t in g for o in g if o != t] for t in GROUPED_TASKS}


@pytest.fixture(scope="module")
def env():
    return KitchenEnv(image_size=8, cameras=("external",), world="affordances")


def _rollout(env, task: str, seed: int) -> tuple[bool, list[str]]:
    """The scripted primitive to its end: (own detector reached, siblings whose detector fired)."""
    env.reset(task, seed)
    ex, fired = Expert(env, seed), set()
    for _ in range(env.max_steps()):
        env.step(ex.act())
        fired |= {o for o in SIBLINGS[task] if DETECTORS[o](env.world)}
        if ex.done:
            break
    return env.success(), sorted(fired)


@pytest.mark.parametrize("task", GROUPED_TASKS)
def test_grouped_primitive_reaches_its_detector_and_no_siblings(env, task):
    runs = [_rollout(env, task, s) for s in SEEDS]
    ok = [o for o, _ in runs]
    assert sum(ok) >= 9, f"{task}: succeeded on {sum(ok)} of {len(ok)} seeds"
    crossed = [(s, f) for s, (_, f) in zip(SEEDS, runs) if f]
    assert not crossed, f"{task} also triggered its group's other detectors: {crossed}"


def test_detectors_are_false_at_reset(env):
    for s in SEEDS:
        env.reset("open_microwave", s)
        assert not any(DETECTORS[t](env.world) for t in GROUPED_TASKS), s
        assert 25 <= np.rad2deg(env.world.joint("microwave_door")) <= 55  # part-open: both door tasks possible


def test_play_covers_each_groups_behaviours_about_equally():
    from sim.play import play_episode
    from sim.primitives import GROUPED_PLAY_LABELS

    n = collections.Counter()
    for seed in range(6):
        b = play_episode(seed, 120, image_size=8, cameras=("external",), world="affordances")
        assert b.sim_labels == list(GROUPED_PLAY_LABELS) and b.extra["scene"]["world"] == "affordances"
        tid, prim = b.sim["task_id"][:, 0].astype(int), b.sim["primitive_index"][:, 0].astype(int)
        for k in set(prim[prim >= 0]):
            n[GROUPED_PLAY_LABELS[tid[prim == k][0]]] += 1
    total = sum(n[t] for t in GROUPED_TASKS)
    for group, tasks in GROUPS.items():
        counts = [n[t] for t in tasks]
        assert min(counts) >= 2 and min(counts) / max(counts) >= 0.5, (group, dict(n))
    for t in GROUPED_TASKS:
        assert 0.06 <= n[t] / total <= 0.3, (t, n[t] / total, dict(n))  # 1/6 each, about (a small sample)
    assert n["place_green_block"] == n["pick_up_green_block"] or n["place_green_block"] == n["pick_up_green_block"] - 1


@pytest.mark.parametrize("task", GROUPED_TASKS)
def test_hand_demo_performs_the_task_and_carries_labels(task):
    from sim.handdemo import hand_demo
    from sim.primitives import GROUPED_PLAY_LABELS

    b = hand_demo(task, seed=1000, image_size=16, world="affordances")
    assert b.extra["success"] == {task: True}
    assert b.metadata == {"task": task, "n_subtasks": "1", "world": "affordances"}
    assert b.extra["scene"]["world"] == "affordances"
    assert b.frames["external"].shape == (len(b.t_ns), 16, 16, 3) and b.frames["external"].std() > 0
    lab = b.sim["task_id"][:, 0].astype(int)
    assert b.sim_labels == list(GROUPED_PLAY_LABELS)
    assert set(lab) == {-1, GROUPED_PLAY_LABELS.index(task)} and lab[0] == -1 and lab[-1] == -1  # idle, task, idle
    assert (lab >= 0).sum() >= 8


def test_hand_demo_log_reads_back_with_its_labels(tmp_path):
    from pipeline.logs.write import write_mcap
    from pipeline.stage import RawLog
    from pipeline.stages import groundtruth
    from sim.handdemo import hand_demo

    b = hand_demo("push_green_block_left", seed=1001, image_size=16, world="affordances")
    gt = groundtruth.run(groundtruth.GroundtruthParams(), {"raw": RawLog(write_mcap(tmp_path / "h.mcap", b), "h", "hand")})
    assert gt.meta["labels"] == b.sim_labels and np.array_equal(gt.arrays["task_id"], b.sim["task_id"])
    assert gt.meta["scene"]["world"] == "affordances"


def test_the_world_reaches_the_episode_and_demo_task_but_not_from_ground_truth(tmp_path):
    """Evaluation must know the demo's world without reading ground truth: the demo's own record says
    it (ingest and demo_task carry it); a kitchen demo's artefacts have no world key, as before."""
    from pipeline.logs.write import write_mcap
    from pipeline.stage import RawLog
    from pipeline.stages import demo_task, ingest
    from sim.handdemo import hand_demo

    metas = {}
    for world in ("affordances", "kitchen"):
        b = hand_demo("close_microwave", seed=1002, image_size=16, world=world)
        raw = RawLog(write_mcap(tmp_path / f"{world}.mcap", b), world, "hand")
        ep = ingest.run(ingest.IngestParams(width=16, height=16), {"raw": raw})
        metas[world] = (ep.meta, demo_task.run(demo_task.DemoTaskParams(), {"episode": ep}).meta)
    assert metas["affordances"][0]["world"] == "affordances"
    assert metas["affordances"][1] == {"task": "close_microwave", "n_subtasks": 1, "world": "affordances"}
    assert "world" not in metas["kitchen"][0]
    assert metas["kitchen"][1] == {"task": "close_microwave", "n_subtasks": 1}


def test_the_world_option_is_validated():
    from sim.dataset import SimConfig, plan
    from pathlib import Path

    with pytest.raises(ConfigError, match="affordances.*kitchen"):
        SimConfig(world="grouped")
    with pytest.raises(ConfigError, match="not evaluated in the kitchen world"):
        SimConfig(demo_tasks=("open_microwave",))
    with pytest.raises(ConfigError, match="not evaluated in the kitchen world"):
        KitchenEnv(image_size=8).reset("push_green_block_left", 0)
    c = SimConfig(world="affordances", demo_tasks=GROUPED_TASKS, probe_tasks=("open_microwave",), episodes=2)
    jobs = plan(c, Path("p"), Path("d"), Path("q"))
    assert all(kw["world"] == "affordances" for _, kw, _ in jobs)
    assert all("world" not in kw for _, kw, _ in plan(SimConfig(episodes=2), Path("p"), Path("d"), Path("q")))
    assert set(GROUPED_TASKS) <= set(TASKS)


@pytest.mark.parametrize("task", GROUPED_TASKS)
def test_a_rollout_says_which_sibling_was_done_instead(env, task):
    """The demo swap's scores (env.rivals): the scripted sibling behaviour, run under ``task``, fires the
    sibling's rival score and not ``task``'s detector; the kitchen world scores no rivals."""
    (sibling,) = SIBLINGS[task]
    hits = 0
    for s in SEEDS[:4]:
        env.reset(task, s)
        assert env.rivals() == {sibling: False}
        env.task = sibling  # the expert performs the sibling from the same start
        ex = Expert(env, s)
        env.task = task
        for _ in range(env.max_steps()):
            env.step(ex.act())
            if ex.done:
                break
        assert not env.success(), (task, s)
        hits += env.rivals()[sibling]
    assert hits >= 3, f"{sibling} was scored under {task} on {hits} of 4 seeds"
    kitchen = KitchenEnv(image_size=8, cameras=("external",))
    kitchen.reset("close_microwave", 0)
    assert kitchen.rivals() == {}


def _door_keypoint_bins(monkeypatch, door_rgba) -> list[int]:
    """The colour-keypoint bins whose x centroid follows the door's angle over SEEDS' resets (r > 0.9),
    with the affordances door in ``door_rgba`` (None: the world's own)."""
    import dataclasses

    import torch

    import sim.worlds as worlds
    from pipeline.policy.model import CK_BINS, CK_FEATURES, colour_keypoints

    monkeypatch.setitem(worlds.WORLDS, "affordances", dataclasses.replace(worlds.AFFORDANCES, door_rgba=door_rgba))
    env = KitchenEnv(image_size=64, cameras=("external",), world="affordances")
    feats, angles = [], []
    for s in SEEDS:
        obs = env.reset("open_microwave", s)
        feats.append(colour_keypoints(torch.from_numpy(obs["frames"]["external"][None].copy())).view(CK_BINS, CK_FEATURES).numpy())
        angles.append(np.rad2deg(env.world.joint("microwave_door")))
    feats, angles = np.asarray(feats), np.asarray(angles)
    return [k for k in range(CK_BINS) if feats[:, k, 2].all() and feats[:, k, 0].std() > 0
            and abs(np.corrcoef(feats[:, k, 0], angles)[0, 1]) > 0.9]


def test_door_rgba_makes_the_door_angle_visible_to_the_colour_keypoints(monkeypatch):
    """The world's dark door is below every colour-keypoint bin, so no keypoint follows its angle (the
    policy cannot see it); ``door_rgba = DOOR_AQUA`` (tried, docs/findings/affordances.md) puts it in a bin
    no other object uses, and that bin's centroid follows the angle. The kitchen keeps its door."""
    import torch

    from pipeline.policy.model import colour_bins
    from sim.appearance import DOOR_AQUA, OBJECT_RGBA
    from sim.worlds import world_spec

    assert world_spec("kitchen").door_rgba is None and world_spec("affordances").door_rgba is None
    b = int(colour_bins(torch.tensor(DOOR_AQUA[:3])).item())
    assert b >= 0 and int(colour_bins(torch.tensor(OBJECT_RGBA["microwave_door"][:3])).item()) == -1
    others = {n: int(colour_bins(torch.tensor(c[:3])).item()) for n, c in OBJECT_RGBA.items() if n != "microwave_door"}
    assert b not in others.values(), f"door bin {b} shared with {[n for n, v in others.items() if v == b]}"
    assert _door_keypoint_bins(monkeypatch, None) == []
    assert _door_keypoint_bins(monkeypatch, DOOR_AQUA), "no colour-keypoint bin follows the aqua door's angle"
