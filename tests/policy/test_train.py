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


def test_both_training_stages_build_their_spec_from_one_shared_block():
    """pretrain and finetune params are one TrainingParams block (flat TOML keys, own defaults);
    TrainSpec takes keywords only, so a reordered field cannot slip into another's place."""
    import dataclasses

    import pytest

    from pipeline.config import build
    from pipeline.errors import ConfigError
    from pipeline.policy.config import TrainingParams
    from pipeline.policy.train import TrainSpec
    from pipeline.stages.finetune import FinetuneParams
    from pipeline.stages.pretrain import PretrainParams

    with pytest.raises(TypeError):
        TrainSpec(10, 0.0, 8, 1e-3, 0.0, 0.1, 1.0, 0)  # positional: refused
    shared = {f.name for f in dataclasses.fields(TrainingParams)}
    assert len(shared) == 10
    for cls in (PretrainParams, FinetuneParams):
        assert issubclass(cls, TrainingParams)
        p = build(cls, {"steps": 7, "lr": 2e-3, "batch": 16, "seed": 3, "augment_px": 2}, "stages.x")  # flat keys
        spec = p.train_spec(cache_obs=False)
        assert (spec.steps, spec.lr, spec.batch, spec.seed, spec.augment_px, spec.cache_obs) == (7, 2e-3, 16, 3, 2, False)
        assert p.train_spec(cache_obs=True).augment_px == 0  # a frozen encoder on cached tokens: no shift
        with pytest.raises(ConfigError, match="steps must be >= 1"):
            build(cls, {"steps": 0}, "stages.x")
    # the defaults that differ stay each stage's own
    assert (PretrainParams().steps, PretrainParams().lr, PretrainParams().max_seconds) == (3000, 1e-3, 3600.0)
    assert (FinetuneParams().steps, FinetuneParams().lr, FinetuneParams().max_seconds) == (100, 3e-3, 300.0)


def test_the_step_bar_is_an_argument_and_changes_no_bit(capsys):
    """``progress`` draws a step bar on stderr (the task's TaskContext says whether, never the
    environment); the weights are the same bits with and without it."""
    import numpy as np

    from pipeline.stage import TaskContext
    from pipeline.stages import pretrain
    from pipeline.policy import synthetic as synth

    eps = synth.play_set(2)
    p = pretrain.PretrainParams(**synth.TINY, steps=4, batch=8)
    quiet = pretrain.run(p, {"episodes": eps})
    assert "pretrain" not in capsys.readouterr().err
    shown = pretrain.run(p, {"episodes": eps}, TaskContext(progress=True))
    assert "pretrain" in capsys.readouterr().err  # a tqdm bar named by the stage
    assert all(np.array_equal(quiet.arrays[k], shown.arrays[k]) for k in quiet.arrays)
