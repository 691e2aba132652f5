"""Each scripted primitive reaches its success detector (>= 95% of seeds; more seeds in the bench)."""
from __future__ import annotations

import numpy as np
import pytest

from sim.env import KitchenEnv
from sim.operator import Expert
from sim.tasks import PRIMITIVE_TASKS, TASKS, DETECTORS

SEEDS = range(5)  # bench/bench_sim.py reports 50 seeds per primitive


@pytest.fixture(scope="module")
def env():
    return KitchenEnv(image_size=16)


def _rollout(env, task: str, seed: int) -> bool:
    env.reset(task, seed)
    ex = Expert(env, seed)
    for _ in range(env.max_steps()):
        env.step(ex.act())
        if env.success():
            return True
    return False


@pytest.mark.parametrize("task", PRIMITIVE_TASKS)
def test_primitive_reaches_its_detector(env, task):
    ok = [_rollout(env, task, s) for s in SEEDS]
    assert np.mean(ok) >= 0.95, f"{task}: succeeded on seeds {[s for s, o in zip(SEEDS, ok) if o]} of {list(SEEDS)}"


def test_detectors_are_false_at_reset(env):
    for s in SEEDS:
        env.reset("cook", s)
        assert not any(DETECTORS[t](env.world) for t in PRIMITIVE_TASKS if t != "reach_green_block")


def test_cook_scores_subtasks_in_order(env):
    env.reset("cook", 0)
    assert env.progress() == 0.0 and not env.success()
    ex = Expert(env, 0)
    seen = []
    for _ in range(TASKS["cook"].max_steps):
        env.step(ex.act())
        seen.append(env.progress())
        if env.success():
            break
    assert env.success() and env.progress() == 1.0
    assert seen == sorted(seen) and {0.25, 0.5, 0.75} <= set(seen)
    assert list(env.subtask_success()) == list(TASKS["cook"].subtasks)


@pytest.mark.parametrize("task", [*PRIMITIVE_TASKS, "cook"])
def test_hand_demo_performs_the_task(task):
    from sim.handdemo import hand_demo

    b = hand_demo(task, seed=1000, image_size=16)
    assert all(b.extra["success"].values()), b.extra["success"]
    assert b.metadata == {"task": task, "n_subtasks": str(len(TASKS[task].subtasks))}
    assert b.joint_pos_rad is None and b.action is None  # images and ground truth only
