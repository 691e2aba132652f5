import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.policy.io import load_policy
from pipeline.stages import pretrain
from schemas.artefact import Artefact
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def test_pretrain_is_reproducible_and_learns():
    eps = synth.play_set(3)
    p = pretrain.PretrainParams(**synth.TINY, steps=60, batch=16, lr=3e-3)
    a = pretrain.run(p, {"episodes": eps})
    b = pretrain.run(p, {"episodes": eps})
    assert a.meta["kind"] == "base" and set(a.arrays) == set(b.arrays)
    assert all(a.arrays[k].tobytes() == b.arrays[k].tobytes() for k in a.arrays)
    tr = a.meta["train"]
    assert tr["steps"] == 60 and tr["loss_last"] < 0.8 * tr["loss_first"], tr
    c = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=60, batch=16, lr=3e-3, seed=1), {"episodes": eps})
    assert any(a.arrays[k].tobytes() != c.arrays[k].tobytes() for k in a.arrays)


def test_policy_artefact_round_trips_through_safetensors_without_pickle():
    eps = synth.play_set(2)
    art = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=2, batch=8), {"episodes": eps})
    data = art.to_bytes()
    assert b"pickle" not in data[:2000] and data[8:9] == b"{"  # a safetensors JSON header, not a pickle
    back = Artefact.from_bytes(data)
    model, norm = load_policy(back)
    assert model.cfg.action_dim == 3 and model.cfg.image_size == 16
    assert model.cfg.proprio_dim == 8  # 4 joint positions + 4 velocities
    assert model.cfg.proprio_keys == ("joint_pos_rad", "joint_vel_rad_s")
    assert np.allclose(norm.am, art.meta["norm"]["action_mean"])


def test_pretrain_bad_inputs_and_params():
    with pytest.raises(StageError, match="no play episodes"):
        pretrain.run(pretrain.PretrainParams(**synth.TINY), {"episodes": {}})
    ep = synth.episode(0)
    del ep.arrays["action"]
    with pytest.raises(StageError, match="'action' is missing"):
        pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=1), {"episodes": {"a" * 64: ep}})
    with pytest.raises(ConfigError, match="steps must be >= 1, got 0"):
        build(pretrain.PretrainParams, {"steps": 0})
    with pytest.raises(ConfigError, match="image_size must be a multiple of 8"):
        build(pretrain.PretrainParams, {"image_size": 60})
    with pytest.raises(ConfigError, match="unknown key"):
        build(pretrain.PretrainParams, {"epochs": 3})
