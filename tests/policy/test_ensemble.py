"""Temporal ensembling: direction of the weights and the gripper command (pipeline/policy/rollout.py)."""
import numpy as np
import pytest

from pipeline.policy.config import PolicyConfig
from pipeline.policy.model import ChunkPolicy
from pipeline.policy.rollout import ChunkRunner


class _Chunks(ChunkRunner):
    """query() returns a chunk whose every action is [t, t, gripper], t = the query step."""

    def query(self, obs):
        grip = 1.0 if self.t % 2 else -1.0
        return np.tile([self.t, self.t, grip], (self.k, 1)).astype(np.float32)


def _run(steps=4, **kw):
    cfg = PolicyConfig(image_size=16, d_model=8, n_heads=2, n_layers=1, ff_dim=8, conv_channels=(4, 4),
                       tokens_per_view=1, keypoints=1, chunk=3, action_dim=3)
    r = _Chunks(ChunkPolicy(cfg), None, m=1.0, **kw)
    return np.stack([r({}) for _ in range(steps)])


def test_newest_first_weights_the_latest_prediction_most():
    old, new = _run(), _run(newest_first=True)
    w = np.exp(-np.arange(3.0))  # step 3 averages the chunks queried at steps 1, 2, 3
    assert old[3, 0] == pytest.approx((w * [1, 2, 3]).sum() / w.sum())
    assert new[3, 0] == pytest.approx((w * [3, 2, 1]).sum() / w.sum())
    assert new[3, 0] > 2.5 > old[3, 0]


def test_gripper_is_the_newest_command_not_an_average():
    avg, newest = _run(), _run(average_gripper=False)
    assert np.all(np.abs(newest[:, 2]) == 1.0) and np.array_equal(newest[:, 2], [-1, 1, -1, 1])
    assert np.any(np.abs(avg[1:, 2]) < 1.0)  # averaging mixes open and close
