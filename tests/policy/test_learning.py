"""End to end on a toy world: play has 'left' and 'right' primitives; adapting to retrieved 'right'
windows must turn an undecided base policy into one that goes right."""
from pipeline.stages import evaluate, finetune, pretrain
from tests.policy import synth
from tests.policy import toyenv  # noqa: F401 - registers env "toy"
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


def test_lora_on_retrieved_windows_performs_the_task_the_base_cannot():
    eps, ret = synth.primitive_play(6)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=300, batch=32, lr=3e-3, augment_px=0),
                        {"episodes": eps})
    ad = finetune.run(finetune.FinetuneParams(steps=150, batch=32, lr=5e-3), {"base": base, "retrieved": ret, "episodes": eps})
    demo = synth.episode(0, kind="hand", task="right")
    p = dict(env="toy", image_size=32, horizon=20, trials=6, record_trials=0)
    ev_base = evaluate.run(evaluate.EvaluateParams(policy="base", **p), {"base": base, "demo": demo})
    ev_hand = evaluate.run(evaluate.EvaluateParams(**p), {"base": base, "adapter": ad, "demo": demo})
    assert ev_hand.arrays["success"].sum() >= 5, ev_hand.arrays["progress"]
    assert ev_base.arrays["success"].sum() <= 1, ev_base.arrays["progress"]
