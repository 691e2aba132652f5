"""train.random_shift: the numpy pad and crop gives the bits of the edge-padded float crop it replaced."""
import torch
import torch.nn.functional as F

from pipeline.policy.train import random_shift
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def padded_float_crop(x: torch.Tensor, pad: int, gen: torch.Generator) -> torch.Tensor:
    """The former implementation: replicate-pad a float copy, crop at the random offset, round back."""
    b, v, s = x.shape[:3]
    flat = x.reshape(b * v, s, s, 3).permute(0, 3, 1, 2).float()
    padded = F.pad(flat, (pad, pad, pad, pad), mode="replicate")
    off = torch.randint(0, 2 * pad + 1, (b * v, 2), generator=gen)
    rows = off[:, 0, None] + torch.arange(s)
    cols = off[:, 1, None] + torch.arange(s)
    out = padded[torch.arange(b * v)[:, None, None, None], torch.arange(3)[None, :, None, None],
                 rows[:, None, :, None], cols[:, None, None, :]]
    return out.round().clamp(0, 255).to(torch.uint8).permute(0, 2, 3, 1).reshape(x.shape)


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
    from tests.policy import synth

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
