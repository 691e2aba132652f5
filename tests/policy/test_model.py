"""The final block computes only the action-query rows; that must not change what the policy predicts."""
import torch

from pipeline.policy.config import PolicyConfig
from pipeline.policy.lora import add_lora
from pipeline.policy.model import ChunkPolicy


def _full_stack(policy: ChunkPolicy, obs: torch.Tensor) -> torch.Tensor:
    """Every block run on all T rows -> (B, T, D) (the untrimmed reference)."""
    x = torch.cat([obs, policy.queries.expand(obs.shape[0], -1, -1)], 1) + policy.pos
    for blk in policy.blocks:
        x = blk(x)
    return x


def _full_act(policy: ChunkPolicy, obs: torch.Tensor) -> torch.Tensor:
    """act() on the untrimmed stack: the chunk read off its last rows."""
    return policy.head(policy.ln(_full_stack(policy, obs)[:, -policy.cfg.chunk:]))


def test_final_block_on_query_rows_predicts_what_the_full_block_does():
    torch.manual_seed(0)
    cfg = PolicyConfig(d_model=32, n_heads=2, ff_dim=64, n_layers=2, chunk=3)
    policy = add_lora(ChunkPolicy(cfg), rank=4, seed=0)
    for n, p in policy.named_parameters():
        if "lora_b" in n:
            p.data.normal_(0, 0.1)  # a trained-looking adapter, not the zero no-op
    obs = torch.randn(5, cfg.n_obs_tokens, cfg.d_model)
    out, ref = policy.act(obs), _full_act(policy, obs)
    assert out.shape == (5, cfg.chunk, cfg.action_dim)
    assert torch.allclose(out, ref, atol=1e-5)
    # control: reading the chunk off the wrong rows of the full stack is detected
    assert not torch.allclose(out, policy.head(policy.ln(_full_stack(policy, obs)[:, :cfg.chunk])), atol=1e-3)
    # gradients agree too (fine-tuning trains through the trimmed block)
    g = [torch.autograd.grad(f(policy, obs).square().sum(), policy.blocks[-1].q.lora_b)[0]
         for f in (ChunkPolicy.act, _full_act)]
    assert torch.allclose(g[0], g[1], atol=1e-5)
