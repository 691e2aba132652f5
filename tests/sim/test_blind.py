"""The blind baseline and the closest-approach diagnostics (sim/blind.py)."""
import numpy as np

from pipeline.policy.rollout import rollout
from sim.env import KitchenEnv


def test_blind_goes_to_region_centres_and_diagnostics_measure_the_miss():
    env = KitchenEnv(64, ("external",))
    r = rollout(env, env.blind_actor(), "press_button", 10_000, 60)  # the button is a fixture: blind finds it
    assert r.success and r.diagnostics["closest_xy_m"] < 0.005
    misses = []
    for seed in range(10_000, 10_004):
        r = rollout(env, env.blind_actor(), "reach_green_block", seed, 60)
        block = env.world.pos("green_block")[:2]
        misses.append((r.diagnostics["closest_xy_m"], float(np.linalg.norm(block - [0.01, 0.50]))))
    # the blind reach ends at the region centre (0.01, 0.50), so its closest approach is about the
    # block's distance from that centre, which the diagnostics must report
    for got, want in misses:
        assert abs(got - want) < 0.012, misses


def test_blind_imagines_the_affordances_worlds_own_layout():
    """In the affordances world the blind operator goes by that world's rules (sim/worlds.py): the green
    block's own region centre and the part-open door's middle angle, not the kitchen's."""
    from sim import layout as L
    from sim.blind import _BlindWorld
    from sim.worlds import AFFORDANCES

    kitchen, aff = KitchenEnv(16, ("external",)), KitchenEnv(16, ("external",), world="affordances")
    for env in (kitchen, aff):
        env.reset("press_button", 10_000)
    bk, ba = _BlindWorld(kitchen.world), _BlindWorld(aff.world)
    assert np.isclose(bk.joint("microwave_door"), np.deg2rad(np.mean(L.DOOR_OPEN_DEG)))
    assert np.isclose(ba.joint("microwave_door"), np.deg2rad(40.0))  # the middle of 25-55 degrees
    (x0, x1), (y0, y1) = AFFORDANCES.regions["green_block"]
    assert np.allclose(ba.pos("green_block")[:2], [(x0 + x1) / 2, (y0 + y1) / 2])
    assert np.allclose(bk.pos("green_block")[:2], [0.01, 0.50])
    assert np.allclose(ba.pos("pot"), bk.pos("pot"))  # regions the world leaves alone stay the kitchen's


def test_evaluate_rolls_out_in_the_demos_world(monkeypatch):
    """The evaluate stage starts the world the demo names (demo_task meta ``world``; none = the kitchen):
    the same params evaluate a grouped task there, and the kitchen refuses it with a fix."""
    import pytest

    from pipeline.errors import ConfigError
    from pipeline.stages import evaluate
    from schemas.layouts import DEMO_TASK

    p = evaluate.EvaluateParams(policy="blind", trials=1, horizon=12, image_size=16, record_trials=0)
    demo = DEMO_TASK.artefact({}, {"task": "open_microwave", "n_subtasks": 1, "world": "affordances"})
    ev = evaluate.run(p, {"demo": demo})
    assert ev.meta["world"] == "affordances" and ev.meta["task"] == "open_microwave" and ev.meta["method"] == "blind"
    with pytest.raises(ConfigError, match="not evaluated in the kitchen world"):
        evaluate.run(p, {"demo": DEMO_TASK.artefact({}, {"task": "open_microwave", "n_subtasks": 1})})
    kitchen = evaluate.run(p, {"demo": DEMO_TASK.artefact({}, {"task": "press_button", "n_subtasks": 1})})
    assert "world" not in kitchen.meta  # a kitchen evaluation's artefact is what it always was
