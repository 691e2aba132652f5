"""merge_lora folds adapters exactly enough; the ONNX export matches the torch policy in onnxruntime."""
import numpy as np
import pytest
import torch

from pipeline.policy.config import PolicyConfig
from pipeline.policy.data import Normaliser
from pipeline.policy.lora import LoRAConv, LoRALinear, add_lora
from pipeline.policy.merge import merge_lora
from pipeline.policy.model import ChunkPolicy, colour_keypoints
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture

TINY = dict(image_size=16, conv_channels=(8, 16), d_model=32, n_heads=2, ff_dim=64, keypoints=4,
            kp_norm=True, colour_keypoints=True)


def trained_looking_adapter(encoder: bool) -> ChunkPolicy:
    """A tiny policy whose adapters hold random (non-zero) updates, as after fine-tuning."""
    torch.manual_seed(0)
    m = add_lora(ChunkPolicy(PolicyConfig(**TINY)), rank=4, alpha=8.0, encoder=encoder)
    with torch.no_grad():
        for mod in m.modules():
            if isinstance(mod, (LoRALinear, LoRAConv)):
                mod.lora_b.normal_(0, 0.2)
    return m.eval()


def observation(cfg: PolicyConfig, b: int = 3, seed: int = 1):
    g = torch.Generator().manual_seed(seed)
    frames = torch.randint(0, 256, (b, len(cfg.cameras), cfg.image_size, cfg.image_size, 3), generator=g,
                           dtype=torch.uint8)
    frames[:, :, 2:6, 3:8] = torch.tensor([40, 200, 60], dtype=torch.uint8)  # a green blob: colour keypoints fire
    return frames, torch.randn(b, cfg.proprio_dim, generator=g)


@pytest.mark.parametrize("encoder", [False, True])
def test_merge_lora_matches_the_adapted_policy_and_leaves_it_untouched(encoder):
    m = trained_looking_adapter(encoder)
    fr, q = observation(m.cfg)
    with torch.no_grad():
        want = m(fr, q)
        base_only = {k: v.clone() for k, v in m.state_dict().items()}
        merged = merge_lora(m)
        got = merged(fr, q)
    assert not any(isinstance(x, (LoRALinear, LoRAConv)) for x in merged.modules())
    assert set(merged.state_dict()) == set(ChunkPolicy(m.cfg).state_dict())  # the base's own names
    assert torch.allclose(got, want, atol=1e-5, rtol=1e-5), (got - want).abs().max()
    assert (want - ChunkPolicy(m.cfg).eval()(fr, q)).abs().max() > 1e-2  # the adapters did change outputs
    assert all(torch.equal(v, m.state_dict()[k]) for k, v in base_only.items())  # the input policy is untouched


def test_onehot_colour_keypoints_equal_the_bincount_ones():
    from pipeline.export.onnx import colour_keypoints_onehot

    fr, _ = observation(PolicyConfig(**TINY), b=4)
    img = fr[:, 0]
    assert torch.allclose(colour_keypoints_onehot(img), colour_keypoints(img), atol=1e-6)


def test_onnx_export_runs_in_onnxruntime_and_matches_torch(tmp_path):
    ort = pytest.importorskip("onnxruntime")
    import json

    import onnx

    from pipeline.export.onnx import DeployPolicy, export_onnx

    m = trained_looking_adapter(encoder=True)
    cfg = m.cfg
    rng = np.random.default_rng(0)
    stats = {"proprio_mean": rng.normal(size=cfg.proprio_dim).tolist(), "proprio_std": (1 + rng.random(cfg.proprio_dim)).tolist(),
             "action_mean": rng.normal(size=cfg.action_dim).tolist(), "action_std": (1 + rng.random(cfg.action_dim)).tolist()}
    norm = Normaliser(stats)
    merged = merge_lora(m)
    path = export_onnx(merged, norm, tmp_path / "policy.onnx", {"task": "press_button"})
    fr, q = observation(cfg, b=2)
    with torch.no_grad():
        # the torch policy as the pipeline runs it: adapters unmerged, normalisation outside
        want = norm.unaction(m(fr, torch.from_numpy(norm.proprio(q.numpy()))).numpy())
        assert np.allclose(DeployPolicy(merged, norm)(fr, q).numpy(), want, atol=1e-4)
    sess = ort.InferenceSession(str(path), providers=["CPUExecutionProvider"])
    assert [i.name for i in sess.get_inputs()] == ["frames", "proprio"]
    assert [o.name for o in sess.get_outputs()] == ["action"]
    got = sess.run(["action"], {"frames": fr.numpy(), "proprio": q.numpy().astype(np.float32)})[0]
    assert got.shape == (2, cfg.chunk, cfg.action_dim)
    assert np.abs(got - want).max() < 1e-4, np.abs(got - want).max()
    props = {p.key: p.value for p in onnx.load(str(path)).metadata_props}
    io = json.loads(props["hand.io"])
    assert io["inputs"]["frames"]["shape"] == ["B", 2, 16, 16, 3] and json.loads(props["hand.task"]) == "press_button"
