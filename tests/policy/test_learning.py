"""End to end on a toy world: play has 'left' and 'right' primitives; adapting to retrieved 'right'
windows must turn an undecided base policy into one that goes right.

Margin (experiments/toy_learning_margin.py, one torch thread, pretrain/fine-tune seeds 0-2, 30 trials
each): base 0/30, adapter 30/30 at every seed. The test asks for >= 10 of 12 against <= 3 of 12,
so a CPU kernel that flips one or two rollouts cannot fail it, while a base that already goes
right, or an adapter that does not learn the task, still does. Proprio is joint positions only: with
velocities the toy policy learns to continue whatever motion it is in (the copycat shortcut), and
the adapter's rate fell to 17-30 of 30 depending on the seed.
"""
import torch

from pipeline.stages import evaluate, finetune, pretrain
from pipeline.policy import synthetic as synth
from pipeline.policy import toyenv  # noqa: F401 - registers env "toy"
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture

TRIALS = 12


def test_lora_on_retrieved_windows_performs_the_task_the_base_cannot():
    threads = torch.get_num_threads()  # the fixture's count (synth.THREADS), a param of both trainings
    assert synth.TINY["threads"] == threads
    eps, ret = synth.primitive_play(6)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=300, batch=32, lr=3e-3, augment_px=0,
                                                proprio=("joint_pos_rad",)), {"episodes": eps})
    ad = finetune.run(finetune.FinetuneParams(steps=300, batch=32, lr=5e-3, threads=threads),
                      {"base": base, "retrieved": ret, "episodes": eps})
    assert base.meta["train"]["threads"] == ad.meta["train"]["threads"] == threads
    demo = synth.episode(0, kind="hand", task="right")
    p = dict(env="toy", image_size=32, horizon=25, trials=TRIALS, record_trials=0)
    ev_base = evaluate.run(evaluate.EvaluateParams(policy="base", **p), {"base": base, "demo": demo})
    ev_hand = evaluate.run(evaluate.EvaluateParams(**p), {"base": base, "adapter": ad, "demo": demo})
    assert ev_hand.arrays["success"].sum() >= 10, ev_hand.arrays["progress"]
    assert ev_base.arrays["success"].sum() <= 3, ev_base.arrays["progress"]
