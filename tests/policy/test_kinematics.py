"""End-effector position as a proprio array: forward kinematics matches the sim's tool centre."""
import numpy as np

from pipeline.policy.data import proprio_vector
from sim.arm import fk, ik


def test_fk_inverts_ik_and_feeds_the_proprio_vector():
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = np.array([rng.uniform(-0.2, 0.3), rng.uniform(0.15, 0.5), rng.uniform(0.01, 0.25)])
        assert np.allclose(fk(ik(p)), p, atol=1e-9)
    q = np.stack([np.r_[ik(np.array([0.1, 0.4, 0.05])), 0.0, 0.0], np.r_[ik(np.array([-0.1, 0.3, 0.2])), 0.0, 0.0]])
    v = proprio_vector({"joint_pos_rad": q}, ("joint_pos_rad", "ee_pos_m"))  # (2, 8 + 3)
    assert v.shape == (2, 11) and np.allclose(v[:, 8:], [[0.1, 0.4, 0.05], [-0.1, 0.3, 0.2]], atol=1e-5)
    logged = {"joint_pos_rad": q, "ee_pos_m": np.zeros((2, 3), np.float32)}  # an /ee_pose topic wins
    assert np.all(proprio_vector(logged, ("ee_pos_m",)) == 0)
