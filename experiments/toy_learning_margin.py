"""How much margin the toy learning test (tests/policy/test_learning.py) has: success of base and
adapter over many trials, for a few pretrain/fine-tune seeds, one torch thread (the fixture's).

    .venv/bin/python experiments/toy_learning_margin.py [horizon] [trials]
"""
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

import torch

from pipeline.stages import evaluate, finetune, pretrain
from pipeline.policy import synthetic as synth
from pipeline.policy import toyenv  # noqa: F401 - registers env "toy"

torch.set_num_threads(1)
horizon = int(sys.argv[1]) if len(sys.argv) > 1 else 20
trials = int(sys.argv[2]) if len(sys.argv) > 2 else 30
ft_steps = int(sys.argv[3]) if len(sys.argv) > 3 else 150
n_play = int(sys.argv[4]) if len(sys.argv) > 4 else 6
proprio = tuple(sys.argv[5].split(",")) if len(sys.argv) > 5 else ("joint_pos_rad", "joint_vel_rad_s")
eps, ret = synth.primitive_play(n_play)
for seed in (0, 1, 2):
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=300, batch=32, lr=3e-3, augment_px=0, proprio=proprio,
                                                seed=seed), {"episodes": eps})
    ad = finetune.run(finetune.FinetuneParams(steps=ft_steps, batch=32, lr=5e-3, seed=seed),
                      {"base": base, "retrieved": ret, "episodes": eps})
    demo = synth.episode(0, kind="hand", task="right")
    p = dict(env="toy", image_size=32, horizon=horizon, trials=trials, record_trials=0)
    eb = evaluate.run(evaluate.EvaluateParams(policy="base", **p), {"base": base, "demo": demo})
    eh = evaluate.run(evaluate.EvaluateParams(**p), {"base": base, "adapter": ad, "demo": demo})
    print(f"seed {seed} horizon {horizon}: base {eb.arrays['success'].sum()}/{trials}  "
          f"adapter {eh.arrays['success'].sum()}/{trials}  adapter progress min {eh.arrays['progress'].min():.2f}",
          flush=True)
