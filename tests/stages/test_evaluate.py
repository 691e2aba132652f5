import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError, StageError
from pipeline.stages import evaluate, finetune, pretrain
from pipeline.policy import synthetic as synth
from pipeline.policy import toyenv  # noqa: F401 - registers env "toy"
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


@pytest.fixture(scope="module")
def policies():
    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=10, batch=8), {"episodes": eps})
    ad = finetune.run(finetune.FinetuneParams(steps=5, batch=8), {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    return base, ad


def _params(**kw):
    kw = {"env": "toy", "image_size": 32, "horizon": 8, "trials": 3, "record_size": 16, **kw}
    return evaluate.EvaluateParams(**kw)


def test_evaluate_is_seeded_and_records_rollouts(policies):
    base, ad = policies
    demo = synth.episode(9, kind="hand", task="right")
    a = evaluate.run(_params(), {"base": base, "adapter": ad, "demo": demo})
    b = evaluate.run(_params(), {"base": base, "adapter": ad, "demo": demo})
    assert a.meta["task"] == "right" and a.meta["trials"] == 3 and a.meta["method"] == "hand"
    assert a.arrays["success"].shape == (3,) and a.arrays["progress"].dtype == np.float32
    assert np.array_equal(a.arrays["progress"], b.arrays["progress"])
    assert np.array_equal(a.arrays["rollout/0/action"], b.arrays["rollout/0/action"])
    fr = a.arrays["rollout/0/frames/external"]
    assert fr.shape[1:] == (16, 16, 3) and len(fr) == a.arrays["steps"][0]
    assert "rollout/1/action" not in a.arrays
    base_only = evaluate.run(_params(policy="base", execution="replay"), {"base": base, "demo": demo})
    assert base_only.meta["method"] == "base"


def test_cook_counts_subtasks(policies):
    base, ad = policies
    ev = evaluate.run(_params(horizon=3), {"base": base, "adapter": ad, "demo": synth.episode(1, kind="hand", task="cook")})
    assert set(ev.meta["subtasks"]) == {"x_half", "y_half"}
    assert all(0 <= v <= 3 for v in ev.meta["subtasks"].values())


def test_evaluate_bad_inputs(policies):
    base, ad = policies
    with pytest.raises(StageError, match="no task"):
        evaluate.run(_params(), {"base": base, "adapter": ad, "demo": synth.episode(1, kind="hand")})
    with pytest.raises(StageError, match="needs an 'adapter'"):
        evaluate.run(_params(), {"base": base, "demo": synth.episode(1, kind="hand", task="right")})
    with pytest.raises(ConfigError, match="execution must be one of"):
        build(evaluate.EvaluateParams, {"execution": "greedy"})
    with pytest.raises(ConfigError, match="env must be one of"):
        build(evaluate.EvaluateParams, {"env": "mars"})
    build(evaluate.EvaluateParams, {"policy": "base"})  # the graph's override for evaluate.base


def test_evaluate_recording_has_the_rollout(policies):
    from viz import record

    base, ad = policies
    p = _params(trials=1)
    ev = evaluate.run(p, {"base": base, "adapter": ad, "demo": synth.episode(2, kind="hand", task="right")})
    rrd = record("evaluate", p, {}, ev, title="toy")
    assert rrd and rrd[:4] == b"RRF2" and len(rrd) > 8 * 16 * 16 * 3


def test_replica_shifts_the_trial_seeds_for_every_method_alike(policies):
    base, ad = policies
    demo = synth.episode(9, kind="hand", task="right")
    r0 = evaluate.run(_params(record_trials=0), {"base": base, "adapter": ad, "demo": demo})
    r1 = evaluate.run(_params(record_trials=0, replica=1), {"base": base, "adapter": ad, "demo": demo})
    b1 = evaluate.run(_params(record_trials=0, replica=1, policy="base"), {"base": base, "demo": demo})
    assert r0.arrays["seed"].tolist() == [10_000, 10_001, 10_002]
    assert r1.arrays["seed"].tolist() == b1.arrays["seed"].tolist() == [10_003, 10_004, 10_005]
    assert r1.meta["replica"] == 1 and r1.meta["train_capped"] is False
    with pytest.raises(StageError, match="no blind baseline"):  # the toy env has none
        evaluate.run(_params(policy="blind"), {"demo": demo})


def test_rollout_returns_a_rollout_and_the_artefact_holds_its_fields(policies):
    import torch

    from pipeline.policy.envs import ENVS
    from pipeline.policy.io import load_policy
    from pipeline.policy.rollout import ChunkRunner, Rollout, rollout

    base, ad = policies
    p = _params(trials=1)
    ev = evaluate.run(p, {"base": base, "adapter": ad, "demo": synth.episode(9, kind="hand", task="right")})
    model, norm = load_policy(base, ad)
    torch.manual_seed(p.seed)
    r = rollout(ENVS.get("toy")(p.image_size, model.cfg.cameras), ChunkRunner(model, norm), "right", p.seed,
                p.horizon, keep_frames=True)
    assert isinstance(r, Rollout) and isinstance(r.success, bool) and 1 <= r.steps <= p.horizon
    assert r.actions.shape == (r.steps, ad.meta["config"]["action_dim"]) and r.actions.dtype == np.float32
    assert set(r.frames) == set(model.cfg.cameras) and len(r.frames["external"]) == r.steps
    assert ev.arrays["success"].tolist() == [r.success] and ev.arrays["steps"].tolist() == [r.steps]
    assert ev.arrays["progress"].tolist() == [np.float32(r.progress)]
    assert np.array_equal(ev.arrays["rollout/0/action"], r.actions)


def test_a_world_variant_needs_an_env_that_has_worlds(policies):
    base, ad = policies
    demo = synth.episode(9, kind="hand", task="right")
    demo.meta["world"] = "affordances"
    with pytest.raises(StageError, match="has no world variants"):
        evaluate.run(_params(), {"base": base, "adapter": ad, "demo": demo})
