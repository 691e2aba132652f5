"""tokens: the frozen base's observation tokens per play log, and fine-tunes that read them."""
import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.stages import finetune, pretrain, tokens
from pipeline.policy import synthetic as synth
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


@pytest.fixture(scope="module")
def world():
    eps = synth.play_set(3)
    for lid, ep in eps.items():
        ep.meta["log_id"] = lid
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=10, batch=8), {"episodes": eps})
    toks = {lid: tokens.run(tokens.TokensParams(), {"base": base, "episode": ep}) for lid, ep in eps.items()}
    return eps, base, toks


def test_tokens_cover_every_frame_of_the_log(world):
    eps, base, toks = world
    lid = sorted(eps)[0]
    t = toks[lid]
    cfg = base.meta["config"]
    n_obs = len(cfg["cameras"]) * (cfg["tokens_per_view"] + 2) + 1  # appearance + colour + keypoint, + proprio
    assert t.arrays["obs"].shape == (24, n_obs, cfg["d_model"]) and t.arrays["obs"].dtype == np.float32
    assert np.array_equal(t.arrays["action"], eps[lid].arrays["action"])
    # frames differ, so tokens differ from frame to frame (the cache is not one repeated row)
    assert np.abs(np.diff(t.arrays["obs"], axis=0)).max() > 0


def test_an_adapter_trained_on_tokens_has_the_bits_of_one_trained_on_frames(world):
    eps, base, toks = world
    ret = synth.retrieved(eps, k=4)
    p = finetune.FinetuneParams(steps=20, batch=8, lr=1e-2)
    from_frames = finetune.run(p, {"base": base, "retrieved": ret, "episodes": eps})
    from_tokens = finetune.run(p, {"base": base, "retrieved": ret, "tokens": toks})
    assert set(from_frames.arrays) == set(from_tokens.arrays)
    assert all(np.array_equal(from_frames.arrays[k], from_tokens.arrays[k]) for k in from_frames.arrays)
    assert from_tokens.meta["train"]["samples"] == from_frames.meta["train"]["samples"]
    # control: the comparison can fail -- uniform weights train other bits from the same tokens
    uni = finetune.run(finetune.FinetuneParams(steps=20, batch=8, lr=1e-2, weighting="uniform"),
                       {"base": base, "retrieved": ret, "tokens": toks})
    assert not all(np.array_equal(uni.arrays[k], from_tokens.arrays[k]) for k in uni.arrays)


def test_tokens_of_another_base_or_log_are_refused(world):
    eps, base, toks = world
    other = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=2, batch=8, seed=5), {"episodes": eps})
    ret = synth.retrieved(eps)
    with pytest.raises(StageError, match="another base policy"):
        finetune.run(finetune.FinetuneParams(steps=1), {"base": other, "retrieved": ret, "tokens": toks})
    bad = synth.retrieved(eps)
    bad.arrays["window"][0] = [20, 99]
    with pytest.raises(StageError, match=r"\[20, 99\) lies outside"):
        finetune.run(finetune.FinetuneParams(steps=1), {"base": base, "retrieved": bad, "tokens": toks})
    with pytest.raises(StageError, match="has no observation tokens"):
        finetune.run(finetune.FinetuneParams(steps=1), {"base": base, "retrieved": ret, "tokens": {}})
    with pytest.raises(StageError, match="need the play frames"):
        finetune.run(finetune.FinetuneParams(steps=1, from_scratch=True), {"base": base, "retrieved": ret, "tokens": toks})
    hand = synth.episode(9, kind="hand")
    with pytest.raises(StageError, match="only play logs"):
        tokens.run(tokens.TokensParams(), {"base": base, "episode": hand})


def test_the_graph_gives_adapters_tokens_and_scratch_frames():
    from dags.graph import graph_for, nodes

    ns = nodes(graph_for(2))
    ins = {k: {i.name: i.node for i in v.inputs} for k, v in ns.items() if k.startswith("finetune.")}
    assert ins["finetune.hand"]["tokens"] == "tokens" and ins["finetune.hand.s1"]["tokens"] == "tokens"
    assert ins["finetune.scratch"]["episodes"] == "ingest" and "tokens" not in ins["finetune.scratch"]
    assert {i.node for i in ns["tokens"].inputs} == {"pretrain", "ingest", "goal"} and ns["tokens"].per == "play"
    paper = nodes(graph_for(2, goal=False))  # a base without the goal cue reads no goal anywhere
    assert not [n for n, v in paper.items() if n != "goal" and "goal" in {i.node for i in v.inputs}]


def test_tokens_recording(world):
    from viz import record

    eps, base, toks = world
    lid = sorted(eps)[0]
    rrd = record("tokens", tokens.TokensParams(), {"base": base, "episode": eps[lid]}, toks[lid], title="tokens")
    assert rrd and rrd[:4] == b"RRF2"


def test_batches_never_end_in_a_sliver_and_do_not_change_the_tokens(world):
    assert tokens.chunks(40, 16) == [(0, 16), (16, 40)]  # the 8-frame remainder joins the batch before it
    assert tokens.chunks(48, 16) == [(0, 16), (16, 32), (32, 48)]
    assert tokens.chunks(10, 512) == [(0, 10)] and tokens.chunks(0, 16) == []
    assert all(b - a >= tokens.MIN_CHUNK for a, b in tokens.chunks(1000, 512))
    _, base, _ = world
    ep = synth.episode(7, t=40)
    ep.meta["log_id"] = "7" * 64
    small = tokens.run(tokens.TokensParams(batch=16), {"base": base, "episode": ep})
    whole = tokens.run(tokens.TokensParams(), {"base": base, "episode": ep})
    assert np.array_equal(small.arrays["obs"], whole.arrays["obs"])
    with pytest.raises(Exception, match="batch must be >= 16"):
        tokens.TokensParams(batch=8)
