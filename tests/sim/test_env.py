"""The evaluation env: observations as ingest yields them, and its bad-input paths."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError
from sim import ACTION_DIM, JOINT_NAMES
from sim.env import KitchenEnv
from sim.tasks import TASKS


@pytest.fixture(scope="module")
def env():
    return KitchenEnv(image_size=24)


def test_observation_layout(env):
    obs = env.reset("press_button", 0)
    assert set(obs) == {"frames", "joint_pos_rad", "joint_vel_rad_s"}
    assert set(obs["frames"]) == {"external", "over_shoulder"}
    for img in obs["frames"].values():
        assert img.shape == (24, 24, 3) and img.dtype == np.uint8
    assert obs["joint_pos_rad"].shape == (len(JOINT_NAMES),) and obs["joint_vel_rad_s"].shape == (len(JOINT_NAMES),)
    assert obs["joint_pos_rad"].dtype == obs["joint_vel_rad_s"].dtype == np.float32  # as ingest's arrays
    obs2 = env.step(np.array([0.02, 0.0, -0.01, -1.0]))
    assert not np.array_equal(obs["joint_pos_rad"], obs2["joint_pos_rad"])
    assert 0.0 <= env.progress() <= 1.0 and set(TASKS) >= {"cook", "reach_green_block"}


def test_reset_is_deterministic_per_seed(env):
    a = env.reset("slide_pot", 7)
    b = env.reset("slide_pot", 7)
    assert np.array_equal(a["frames"]["external"], b["frames"]["external"])
    c = env.reset("slide_pot", 8)
    assert not np.array_equal(a["frames"]["external"], c["frames"]["external"])


def test_bad_inputs_are_rejected(env):
    with pytest.raises(ConfigError, match="unknown task"):
        env.reset("make_coffee", 0)
    env.reset("turn_knob", 0)
    with pytest.raises(ConfigError, match=f"{ACTION_DIM} finite"):
        env.step(np.zeros(3))
    with pytest.raises(ConfigError, match="finite"):
        env.step(np.array([np.nan, 0, 0, 0]))
    with pytest.raises(ConfigError, match="unknown camera"):
        KitchenEnv(image_size=8, cameras=("wrist",))


def test_only_the_chosen_cameras(env):
    e = KitchenEnv(image_size=8, cameras=("external",))
    assert set(e.reset("cook", 0)["frames"]) == {"external"}
    assert e.subtask_success() == dict.fromkeys(TASKS["cook"].subtasks, False)


def test_recorded_rollout_writes_mcap_and_rerun(tmp_path):
    from pipeline.logs.write import write_mcap
    from pipeline.stage import RawLog
    from pipeline.stages import ingest
    from sim.operator import Expert
    from viz.rollout import record_rollout

    env = KitchenEnv(image_size=16)
    env.reset("press_button", 3, record=True)
    ex = Expert(env, 3)
    for _ in range(8):
        env.step(ex.act())
    b = env.rollout_bundle()
    assert len(b.t_ns) == 8 and b.action.shape == (8, ACTION_DIM) and b.frames["external"].shape == (8, 16, 16, 3)
    ep = ingest.run(ingest.IngestParams(width=16, height=16), {"raw": RawLog(write_mcap(tmp_path / "r.mcap", b), "r", "play")})
    np.testing.assert_allclose(ep.arrays["action"], b.action, atol=1e-6)
    rrd = record_rollout(b, tmp_path / "r.rrd")
    assert rrd.stat().st_size > 1000
    with pytest.raises(ConfigError, match="nothing recorded"):
        env.rollout_bundle()


def test_objects_rest_after_reset(env):
    for seed in range(3):
        env.reset("cook", seed)
        before = env.world.object_state()
        for _ in range(5):  # 1 s with the arm holding still
            env.step(np.array([0.0, 0.0, 0.0, -1.0]))
        assert np.abs(env.world.object_state() - before).max() < 2e-3, seed


def test_a_multi_step_task_reports_the_step_each_subtask_was_done_at():
    """Scoring only: cook's diagnostics say when each subtask's detector fired (-1: never), for the
    report's switch-time diagnostic; a one-subtask task's diagnostics are as they were."""
    from sim.operator import Expert

    e = KitchenEnv(image_size=24, cameras=("external",))
    e.reset("cook", 3)
    ex = Expert(e, 3)
    for _ in range(60):
        e.step(ex.act())
        if e.subtask_success()["slide_pot"]:
            break
    d = e.diagnostics()
    assert set(d) >= {f"done_step/{n}" for n in TASKS["cook"].subtasks}
    assert 0 < d["done_step/slide_pot"] <= e.t and d["done_step/turn_knob"] == -1
    e.reset("press_button", 0)
    assert not any(k.startswith("done_step/") for k in e.diagnostics())
