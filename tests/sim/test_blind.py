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
