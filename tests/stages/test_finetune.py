import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.policy.data import retrieved_samples
from pipeline.policy.io import load_policy
from pipeline.stages import finetune, pretrain
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


@pytest.fixture(scope="module")
def world():
    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=10, batch=8), {"episodes": eps})
    return eps, base


def test_graph_overrides_are_accepted():
    from dags.graph import POLICY_METHODS

    for _, over in POLICY_METHODS.values():
        build(finetune.FinetuneParams, over)
    with pytest.raises(ConfigError, match="weighting must be one of"):
        build(finetune.FinetuneParams, {"weighting": "cost"})
    with pytest.raises(ConfigError, match="rank must be >= 1, got 0"):
        build(finetune.FinetuneParams, {"rank": 0})


def test_weights_follow_retrieval_or_are_uniform(world):
    eps, _ = world
    ret = synth.retrieved(eps, k=3)
    w = retrieved_samples(ret, eps, synth.CAMS, 16, 5).weight
    u = retrieved_samples(ret, eps, synth.CAMS, 16, 5, uniform=True).weight
    lens = np.diff(ret.arrays["window"], axis=1)[:, 0]
    expect = np.repeat(ret.arrays["weight"], lens)
    assert np.allclose(w, expect / expect.mean(), rtol=1e-5)
    assert np.allclose(u, 1.0) and len(u) == lens.sum()


def test_adapter_changes_the_policy_and_scratch_is_full(world):
    eps, base = world
    ret = synth.retrieved(eps)
    ins = {"base": base, "retrieved": ret, "episodes": eps}
    ad = finetune.run(finetune.FinetuneParams(steps=30, batch=8, lr=1e-2), ins)
    assert ad.meta["lora"] == {"rank": 8, "alpha": 8.0} and 0 < ad.meta["train"]["trainable_share"] < 0.5
    assert ad.meta["task"] == "reach_green_block" and ad.meta["weighting"] == "retrieval"
    import torch

    fr = torch.zeros(1, 2, 16, 16, 3, dtype=torch.uint8)
    m0, _ = load_policy(base)
    q = torch.zeros(1, m0.cfg.proprio_dim)
    m1, _ = load_policy(base, ad)
    assert not torch.allclose(m0(fr, q), m1(fr, q))
    full = finetune.run(finetune.FinetuneParams(steps=3, batch=8, from_scratch=True), ins)
    assert full.meta["kind"] == "full" and set(full.arrays) == set(base.arrays)
    m2, _ = load_policy(base, full)
    assert m2(fr, q).shape == (1, 5, 3)


def test_adapter_refuses_another_base_and_bad_windows(world):
    eps, base = world
    ad = finetune.run(finetune.FinetuneParams(steps=2, batch=8), {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    other = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=2, batch=8, seed=5), {"episodes": eps})
    with pytest.raises(StageError, match="different base"):
        load_policy(other, ad)
    bad = synth.retrieved(eps)
    bad.arrays["window"][0] = [20, 99]
    with pytest.raises(StageError, match=r"\[20, 99\) lies outside"):
        finetune.run(finetune.FinetuneParams(steps=1), {"base": base, "retrieved": bad, "episodes": eps})
    gone = synth.retrieved(eps)
    with pytest.raises(StageError, match="has no episode"):
        finetune.run(finetune.FinetuneParams(steps=1), {"base": base, "retrieved": gone, "episodes": {}})


def test_pretrain_and_finetune_recordings(world):
    from viz import record

    eps, base = world
    ret = synth.retrieved(eps)
    ad = finetune.run(finetune.FinetuneParams(steps=2, batch=8), {"base": base, "retrieved": ret, "episodes": eps})
    for stage, art, ins in (("pretrain", base, {}), ("finetune", ad, {"retrieved": ret})):
        rrd = record(stage, finetune.FinetuneParams(), ins, art, title=stage)
        assert rrd and rrd[:4] == b"RRF2"
