"""A whole-graph toy world: synthetic play and hand logs, tiny policy budgets, the toy env."""
from __future__ import annotations

from pathlib import Path

from pipeline.project import load_project
from tests.conftest import write_hand, write_play

# Tiny budgets for every stage that trains or rolls out (numbers meaningless, wiring real).
TINY_STAGES = [
    "stages.pretrain.cameras=['external']", "stages.pretrain.image_size=16", "stages.pretrain.d_model=32",
    "stages.pretrain.n_heads=2", "stages.pretrain.ff_dim=64", "stages.pretrain.tokens_per_view=2",
    "stages.pretrain.conv_channels=[8, 16]", "stages.pretrain.keypoints=4", "stages.pretrain.steps=4",
    "stages.pretrain.batch=8", "stages.finetune.steps=2", "stages.finetune.batch=8",
    "stages.evaluate.env='toy_synth'", "stages.evaluate.trials=1", "stages.evaluate.horizon=3",
    "stages.evaluate.image_size=32", "stages.evaluate.record_size=8",
]


def _register_env() -> None:
    """Env "toy_synth": the toy env with the synthetic logs' proprio (N_JOINTS pos + vel)."""
    import numpy as np

    from pipeline.logs.synthetic import N_JOINTS
    from pipeline.policy.envs import ENVS
    from pipeline.policy.toyenv import ToyEnv

    class SynthEnv(ToyEnv):
        def _obs(self):
            obs = super()._obs()
            for k in ("joint_pos_rad", "joint_vel_rad_s"):
                obs[k] = np.resize(obs[k], N_JOINTS).astype(np.float32)
            return obs

        def blind_actor(self, seed: int = 0):  # method "blind": never looks, holds still
            return lambda obs: np.zeros(2, np.float32)

    if "toy_synth" not in ENVS:
        ENVS.add("toy_synth", lambda image_size, cameras: SynthEnv(image_size, cameras))


def make_world(root: Path, n_play: int = 3, n_hand: int = 1, extra: list[str] | None = None):
    """-> (config, play folder, hand folder) with logs written by the public writers."""
    _register_env()
    play, hand = root / "play", root / "hand"
    write_play(play, n_play, n_frames=30)
    write_hand(hand, n_hand, n_frames=30)
    cfg = load_project(None, [f"dataset.play=['{play}']", f"dataset.demo=['{hand}']", "run.viz=false",
                              "run.progress=false", "run.jobs=1", *TINY_STAGES, *(extra or [])])
    return cfg, play, hand
