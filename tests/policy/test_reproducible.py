"""Same data, config and thread count -> bit-identical base and adapters (issue 11, Deliver 1).

The control runs change one thing (the seed) and must differ, so the equality checks can fail.
Between runs the global torch RNG is stirred: nothing may depend on what the process ran before.
"""
import numpy as np
import torch

from pipeline.stages import finetune, pretrain
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def _pair(seed: int, threads: int):
    eps, ret = synth.primitive_play(3)
    torch.rand(1000)  # stir the global RNG: an unseeded draw would now differ between calls
    base = pretrain.run(pretrain.PretrainParams(**{**synth.TINY, "threads": threads}, steps=20, batch=16,
                                                augment_px=2, seed=seed), {"episodes": eps})
    torch.rand(1000)
    ad = finetune.run(finetune.FinetuneParams(steps=20, batch=16, seed=seed, threads=threads),
                      {"base": base, "retrieved": ret, "episodes": eps})
    return base, ad


def _same(a, b) -> bool:
    return sorted(a.arrays) == sorted(b.arrays) and all(
        np.array_equal(a.arrays[k], b.arrays[k]) for k in a.arrays)


def test_same_data_config_and_threads_give_bit_identical_base_and_adapter():
    threads = torch.get_num_threads()
    base1, ad1 = _pair(0, threads)
    base2, ad2 = _pair(0, threads)
    assert _same(base1, base2)
    assert _same(ad1, ad2)
    assert ad1.meta["base_digest"] == ad2.meta["base_digest"]
    for art in (base1, ad1):
        assert art.meta["train"]["threads"] == threads and not art.meta["train"]["capped"]
    # control: another seed gives other weights, so the equality above is not vacuous
    base3, ad3 = _pair(1, threads)
    assert not _same(base1, base3)
    assert not _same(ad1, ad3)


def test_lora_init_is_seeded_not_global():
    from pipeline.policy.config import PolicyConfig
    from pipeline.policy.lora import adapter_state, add_lora
    from pipeline.policy.model import ChunkPolicy

    cfg = PolicyConfig(**{k: v for k, v in synth.TINY.items() if k not in ("threads", "goal")})

    def init(seed):
        torch.manual_seed(0)
        m = ChunkPolicy(cfg)
        torch.rand(int(np.random.default_rng().integers(1, 100)))  # whatever ran before
        return adapter_state(add_lora(m, rank=2, seed=seed))

    a, b, c = init(3), init(3), init(4)
    assert all(torch.equal(a[k], b[k]) for k in a)
    assert not all(torch.equal(a[k], c[k]) for k in a if "lora_a" in k)


def test_time_cap_is_a_guard_that_stops_and_says_so():
    eps, _ = synth.primitive_play(2)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=50, batch=8, augment_px=0,
                                                max_seconds=1e-9), {"episodes": eps})
    tr = base.meta["train"]
    assert tr["capped"] and tr["ended_by"] == "max_seconds" and tr["steps"] < tr["steps_planned"] == 50
