"""train.random_shift: the numpy pad and crop gives the bits of the edge-padded float crop it replaced."""
import torch

from pipeline.policy.shift_reference import padded_float_crop
from pipeline.policy.train import random_shift
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def test_random_shift_matches_padded_float_crop_bit_for_bit():
    x = torch.randint(0, 256, (5, 2, 16, 16, 3), dtype=torch.uint8, generator=torch.Generator().manual_seed(0))
    for pad in (1, 4):
        got = random_shift(x, pad, torch.Generator().manual_seed(7))
        want = padded_float_crop(x, pad, torch.Generator().manual_seed(7))
        assert got.dtype == torch.uint8 and got.shape == x.shape
        assert torch.equal(got, want)
        # control: another seed shifts otherwise, and a shift is not the identity
        assert not torch.equal(got, padded_float_crop(x, pad, torch.Generator().manual_seed(8)))
        assert not torch.equal(got, x)


def test_a_pretraining_with_it_has_the_bits_of_one_with_padded_float_crop(monkeypatch):
    """Equal values are not enough: the convolutions choose their kernels by memory layout, so the
    shifted views must also be laid out as the former ones were (channels first)."""
    import numpy as np

    import pipeline.policy.train as T
    from pipeline.stages import pretrain
    from pipeline.policy import synthetic as synth

    x = torch.randint(0, 256, (3, 2, 8, 8, 3), dtype=torch.uint8)
    g1, g2 = torch.Generator().manual_seed(1), torch.Generator().manual_seed(1)
    assert random_shift(x, 2, g1).stride() == padded_float_crop(x, 2, g2).stride()
    eps = synth.play_set(3)
    p = pretrain.PretrainParams(**synth.TINY, steps=30, batch=8, augment_px=4)
    ours = pretrain.run(p, {"episodes": eps})
    monkeypatch.setattr(T, "random_shift", padded_float_crop)
    theirs = pretrain.run(p, {"episodes": eps})
    assert all(np.array_equal(ours.arrays[k], theirs.arrays[k]) for k in ours.arrays)
    # control: a channels-last copy of the same views (equal values) trains other bits
    monkeypatch.setattr(T, "random_shift", lambda v, pad, gen: padded_float_crop(v, pad, gen).contiguous())
    other = pretrain.run(p, {"episodes": eps})
    assert not all(np.array_equal(ours.arrays[k], other.arrays[k]) for k in ours.arrays)
