"""pipeline/policy/optim.AdamW against torch.optim.AdamW: the same bits, step for step."""
import torch

from pipeline.policy.optim import AdamW
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def _run(make_opt, lrs, seed=0):
    torch.manual_seed(seed)
    net = torch.nn.Sequential(torch.nn.Linear(6, 16), torch.nn.GELU(), torch.nn.Linear(16, 3))
    frozen = torch.nn.Parameter(torch.ones(3))  # never gets a grad: must not move or count steps
    opt = make_opt(list(net.parameters()) + [frozen])
    x, y = torch.randn(32, 6), torch.randn(32, 3)
    for lr in lrs:
        opt.param_groups[0]["lr"] = lr
        opt.zero_grad(set_to_none=True)
        torch.nn.functional.l1_loss(net(x), y).backward()
        opt.step()
    return [p.detach().clone() for p in net.parameters()] + [frozen.detach().clone()]


def test_adamw_is_bit_identical_to_torch_and_a_changed_setting_shows():
    lrs = [3e-3 * (0.5 + 0.5 * (i % 7) / 7) for i in range(40)]  # a moving schedule
    ours = _run(lambda ps: AdamW(ps, lr=3e-3, weight_decay=1e-3), lrs)
    theirs = _run(lambda ps: torch.optim.AdamW(ps, lr=3e-3, weight_decay=1e-3, foreach=False), lrs)
    assert all(torch.equal(a, b) for a, b in zip(ours, theirs))
    assert torch.equal(ours[-1], torch.ones(3))
    # control: the comparison can fail -- another weight decay moves the weights
    other = _run(lambda ps: AdamW(ps, lr=3e-3, weight_decay=2e-3), lrs)
    assert not all(torch.equal(a, b) for a, b in zip(ours, other))
