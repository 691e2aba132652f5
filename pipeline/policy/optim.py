"""AdamW with decoupled weight decay: the arithmetic of torch's single-tensor CPU path, without
``torch.optim``.

Any ``torch.optim`` optimiser imports ``torch._dynamo`` on construction (its methods are wrapped in
``_disable_dynamo``), which costs ~1.7 s of a ``hand adapt`` run on this CPU. This class does the same
per-tensor updates in the same order, so training is bit-identical to ``torch.optim.AdamW(foreach=
False)`` -- ``tests/policy/test_optim.py`` checks that step for step, with a control.
"""
from __future__ import annotations

import torch


class AdamW:
    """``param_groups[0]["lr"]`` may be changed between steps (the schedule), as with torch's."""

    def __init__(self, params: list[torch.nn.Parameter], lr: float, weight_decay: float = 1e-2,
                 betas: tuple[float, float] = (0.9, 0.999), eps: float = 1e-8):
        self.params = list(params)
        if not self.params:
            raise ValueError("AdamW got an empty parameter list")
        self.param_groups = [{"lr": float(lr)}]
        self.weight_decay, (self.beta1, self.beta2), self.eps = float(weight_decay), betas, float(eps)
        self.steps = [0] * len(self.params)  # per tensor, as torch counts them (a tensor without grad skips)
        self.exp_avg = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]
        self.exp_avg_sq = [torch.zeros_like(p, memory_format=torch.preserve_format) for p in self.params]

    def zero_grad(self, set_to_none: bool = True) -> None:
        for p in self.params:
            if set_to_none:
                p.grad = None
            elif p.grad is not None:
                p.grad.zero_()

    @torch.no_grad()
    def step(self) -> None:
        lr, b1, b2 = self.param_groups[0]["lr"], self.beta1, self.beta2
        for i, p in enumerate(self.params):
            if p.grad is None:
                continue
            self.steps[i] += 1
            step = float(self.steps[i])
            p.mul_(1 - lr * self.weight_decay)
            self.exp_avg[i].lerp_(p.grad, 1 - b1)
            self.exp_avg_sq[i].mul_(b2).addcmul_(p.grad, p.grad, value=1 - b2)
            step_size = lr / (1 - b1 ** step)
            denom = (self.exp_avg_sq[i].sqrt() / (1 - b2 ** step) ** 0.5).add_(self.eps)
            p.addcdiv_(self.exp_avg[i], denom, value=-step_size)
