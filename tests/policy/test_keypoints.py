"""Keypoints that localise, and encoder LoRA that keeps the base frozen."""
import numpy as np
import torch

from pipeline.policy.config import PolicyConfig
from pipeline.policy.io import load_policy
from pipeline.policy.lora import adapter_parameters, add_lora, has_encoder_lora, trainable_share
from pipeline.policy.model import ChunkPolicy
from pipeline.stages import finetune, pretrain
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def test_normalised_keypoints_are_sharp_and_follow_the_object():
    torch.manual_seed(0)
    cfg = PolicyConfig(image_size=32, conv_channels=(8, 16), d_model=32, n_heads=2, ff_dim=64, keypoints=4, kp_norm=True)
    enc = ChunkPolicy(cfg).encoders["external"]
    img = torch.zeros(2, 32, 32, 3, dtype=torch.uint8)
    img[0, 4:8, 4:8] = torch.tensor([0, 255, 0], dtype=torch.uint8)  # green square top-left
    img[1, 24:28, 24:28] = torch.tensor([0, 255, 0], dtype=torch.uint8)  # ... bottom-right
    h, _ = enc.trunk(img)
    logit = enc.kp(h).flatten(2)
    z = (logit - logit.mean(-1, keepdim=True)) / (logit.std(-1, keepdim=True) + 1e-5)
    heat = (z * enc.kp_beta.exp()[:, None]).softmax(-1)  # (2, P, HW)
    assert heat.max(-1).values.min() > 20 / heat.shape[-1]  # far from uniform (the old softmax was ~1x)
    with torch.no_grad():
        kx = (heat.view(2, 4, 16, 16).sum(2) * enc.grid).sum(-1)  # (2, P)
    assert (kx[1] - kx[0]).abs().max() > 0.3  # some keypoint moves with the square


def test_encoder_lora_share_no_op_and_frozen_base():
    m = add_lora(ChunkPolicy(PolicyConfig()), rank=8, alpha=8, encoder=True)
    assert has_encoder_lora(m) and 0.001 <= trainable_share(m) <= 0.02, trainable_share(m)
    assert all(".lora_" in n for n, p in m.named_parameters() if p.requires_grad)
    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=5, batch=8, kp_norm=True), {"episodes": eps})
    before = {k: v.copy() for k, v in base.arrays.items()}
    fr = torch.from_numpy(np.stack([eps[sorted(eps)[0]].arrays[f"frames/{c}"][:2, ::2, ::2] for c in synth.CAMS], 1))
    m0, _ = load_policy(base)
    q = torch.zeros(2, m0.cfg.proprio_dim)  # joint positions and velocities
    ref = m0(fr, q)
    add_lora(m0, encoder=True)
    assert torch.equal(ref, m0(fr, q))  # zero-initialised B: an untrained adapter changes nothing
    assert base.meta["config"]["kp_norm"] is True and "encoders.external.kp_beta" in base.arrays
    ad = finetune.run(finetune.FinetuneParams(steps=20, batch=8, lr=1e-2, encoder_lora=True),
                      {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    assert ad.meta["lora"]["encoder"] is True
    assert any(k.startswith("encoders.") and k.endswith("kp.lora_b") and np.abs(v).sum() > 0 for k, v in ad.arrays.items())
    assert all(".lora_" in k for k in ad.arrays)
    for k, v in before.items():
        assert base.arrays[k].tobytes() == v.tobytes(), k
    m1, _ = load_policy(base, ad)
    assert sum(p.numel() for p in adapter_parameters(m1)) == sum(v.size for v in ad.arrays.values())
    assert not torch.allclose(ref, m1(fr, q))


def test_colour_keypoints_locate_a_coloured_square_and_flag_absent_colours():
    from pipeline.policy.model import CK_BINS, CK_FEATURES, colour_keypoints

    img = torch.full((2, 32, 32, 3), 128, dtype=torch.uint8)  # grey: no object colour
    img[0, 4:8, 4:8] = torch.tensor([0, 200, 0], dtype=torch.uint8)  # green square, centre (6, 6) px
    img[1, 20:24, 26:30] = torch.tensor([0, 200, 0], dtype=torch.uint8)  # ... centre (28, 22) px
    f = colour_keypoints(img).view(2, CK_BINS, CK_FEATURES)
    present = f[..., 2] > 0
    assert present.sum(1).tolist() == [1, 1]  # exactly one colour bin fires, the same one
    b = int(present[0].nonzero()[0, 0])
    assert bool(present[1, b])
    to_px = lambda v: (float(v) + 1) / 2 * 32  # noqa: E731  [-1, 1] -> px
    assert abs(to_px(f[0, b, 0]) - 6) < 1e-4 and abs(to_px(f[0, b, 1]) - 6) < 1e-4
    assert abs(to_px(f[1, b, 0]) - 28) < 1e-4 and abs(to_px(f[1, b, 1]) - 22) < 1e-4
    assert torch.all(f[0, ~present[0]] == 0)  # absent colours: centroid 0, flag 0, mass 0


def test_colour_keypoint_token_is_one_more_token_per_view():
    cfg = PolicyConfig(image_size=16, conv_channels=(8, 16), d_model=32, n_heads=2, ff_dim=64, keypoints=4,
                       tokens_per_view=2, proprio_dim=3, colour_keypoints=True)
    m = ChunkPolicy(cfg)
    fr = torch.zeros(2, 2, 16, 16, 3, dtype=torch.uint8)
    obs = m.obs_tokens(fr, torch.zeros(2, 3))
    assert obs.shape == (2, cfg.n_obs_tokens, 32) and cfg.n_obs_tokens == 2 * (2 + 1 + 1) + 1
    assert m(fr, torch.zeros(2, 3)).shape == (2, cfg.chunk, cfg.action_dim)


def test_exact_colour_keypoints_read_the_unshifted_views():
    from pipeline.policy.train import random_shift

    torch.manual_seed(0)
    cfg = PolicyConfig(image_size=32, conv_channels=(8, 16), d_model=32, n_heads=2, ff_dim=64, keypoints=4,
                       colour_keypoints=True)
    enc = ChunkPolicy(cfg).encoders["external"]
    img = torch.zeros(1, 1, 32, 32, 3, dtype=torch.uint8)
    img[..., 10:14, 10:14, :] = torch.tensor([0, 255, 0], dtype=torch.uint8)
    shifted = random_shift(img, 4, torch.Generator().manual_seed(3))
    assert not torch.equal(shifted, img)
    with torch.no_grad():
        _, plain = enc.trunk(img[:, 0])
        _, moved = enc.trunk(shifted[:, 0])
        _, exact = enc.trunk(shifted[:, 0], img[:, 0])
    ck = -1  # the colour-keypoint token is the last appearance token
    torch.testing.assert_close(exact[:, ck], plain[:, ck])  # positions as in the unshifted view
    assert not torch.allclose(moved[:, ck], plain[:, ck])  # the plain augmentation moves them
    torch.testing.assert_close(exact[:, :ck], moved[:, :ck])  # the conv tokens still see the shift
