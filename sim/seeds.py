"""Seed ranges: what may be tuned on (dev) and what is reported (test).

Every default, threshold and calibration is chosen on the dev ranges; README tables and the
benchmark report use the test ranges only, which nothing was tuned on. Play data is training data
and keeps its own seeds (``SimConfig.seed``).
"""
from __future__ import annotations

DEV_DEMO_SEEDS = range(1000, 2000)  # hand demos and probes used for tuning (the old demo_seed 1000 lives here)
TEST_DEMO_SEEDS = range(5000, 6000)  # hand demos and probes that are reported
DEV_EVAL_SEEDS = range(10_000, 20_000)  # rollout reset seeds for tuning (the old evaluate seed 10000 lives here)
TEST_EVAL_SEEDS = range(50_000, 60_000)  # rollout reset seeds that are reported


def split_of(seed: int, kind: str = "demo") -> str:
    """'dev' or 'test' for a demo or eval seed; ValueError for a seed in neither range."""
    ranges = {"demo": (DEV_DEMO_SEEDS, TEST_DEMO_SEEDS), "eval": (DEV_EVAL_SEEDS, TEST_EVAL_SEEDS)}
    if kind not in ranges:
        raise ValueError(f"kind must be one of {sorted(ranges)}, got {kind!r}")
    dev, test = ranges[kind]
    if seed in dev:
        return "dev"
    if seed in test:
        return "test"
    raise ValueError(f"{kind} seed {seed} is in neither the dev range {dev} nor the test range {test}; "
                     f"pick one from sim/seeds.py")
