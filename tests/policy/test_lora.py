import numpy as np
import pytest
import torch

from pipeline.policy.config import PolicyConfig
from pipeline.policy.lora import adapter_parameters, add_lora, trainable_share
from pipeline.policy.model import ChunkPolicy
from pipeline.stages import finetune, pretrain
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def test_default_policy_trainable_share_is_in_paper_range():
    m = add_lora(ChunkPolicy(PolicyConfig()), rank=8, alpha=8)
    share = trainable_share(m)
    assert 0.001 <= share <= 0.02, share
    assert all(".lora_" in n for n, p in m.named_parameters() if p.requires_grad)


def test_untrained_adapter_is_a_no_op():
    torch.manual_seed(0)
    cfg = PolicyConfig(image_size=16, conv_channels=(8, 16), d_model=32, n_heads=2, ff_dim=64)
    m = ChunkPolicy(cfg).eval()
    fr = torch.randint(0, 255, (2, 2, 16, 16, 3), dtype=torch.uint8)
    q = torch.randn(2, cfg.proprio_dim)
    before = m(fr, q)
    add_lora(m)
    assert torch.equal(before, m(fr, q))
    with pytest.raises(ValueError, match="already has a LoRA"):
        add_lora(m)


def test_finetune_leaves_base_bit_identical_and_trains_only_adapters():
    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=5, batch=8), {"episodes": eps})
    before = {k: v.copy() for k, v in base.arrays.items()}
    ad = finetune.run(finetune.FinetuneParams(steps=20, batch=8, lr=1e-2),
                      {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    assert ad.meta["kind"] == "adapter"
    assert set(ad.arrays) and all(".lora_" in k for k in ad.arrays)
    assert any(np.abs(v).sum() > 0 for k, v in ad.arrays.items() if k.endswith("lora_b"))  # adapters moved
    for k, v in before.items():
        assert base.arrays[k].tobytes() == v.tobytes(), k  # the stored base did not change


def test_training_adapters_leaves_every_base_tensor_of_the_live_model_unchanged():
    from pipeline.policy.data import Normaliser, norm_stats, retrieved_samples
    from pipeline.policy.io import load_policy
    from pipeline.policy.lora import base_state
    from pipeline.policy.train import TrainSpec, train

    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=3, batch=8), {"episodes": eps})
    model, norm = load_policy(base)
    add_lora(model)
    before = base_state(model)
    data = retrieved_samples(synth.retrieved(eps), eps, synth.CAMS, 16, 5, proprio=model.cfg.proprio_keys)
    spec = TrainSpec(steps=30, max_seconds=0, batch=8, lr=1e-2, weight_decay=1e-1, warmup_frac=0.1, grad_clip=1.0, seed=0,
                     augment_px=0, cache_obs=False)  # encoder runs every step too
    summary = train(model, adapter_parameters(model), data, norm, spec)
    after = base_state(model)
    assert summary["steps"] == 30 and set(before) == set(after)
    for k in before:
        assert torch.equal(before[k], after[k]), k
    assert any(p.abs().sum() > 0 for n, p in model.named_parameters() if n.endswith("lora_b"))
    # control: the same loop with the base unfrozen does change it (so this test can fail)
    for p in model.parameters():
        p.requires_grad_(True)
    train(model, list(model.parameters()), data, norm, spec)
    assert any(not torch.equal(before[k], v) for k, v in base_state(model).items())


def test_only_adapter_parameters_reach_the_optimiser(monkeypatch):
    import pipeline.policy.train as train_mod

    seen = []
    real = train_mod.AdamW

    def spy(params, **kw):
        params = list(params)
        seen.append(params)
        return real(params, **kw)

    monkeypatch.setattr(train_mod, "AdamW", spy)
    eps = synth.play_set(2)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=2, batch=8), {"episodes": eps})
    seen.clear()
    finetune.run(finetune.FinetuneParams(steps=3, batch=8), {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    (params,) = seen
    m = add_lora(ChunkPolicy(__import__("pipeline.policy.io", fromlist=["x"]).config_from_dict(base.meta["config"])))
    assert sum(p.numel() for p in params) == sum(p.numel() for p in adapter_parameters(m))
    assert all(p.requires_grad for p in params)
