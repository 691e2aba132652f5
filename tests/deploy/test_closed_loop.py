"""Closed loop: evaluate's "onnx" policy (the exported file through pipeline/deploy only) succeeds trial for
trial where the torch evaluation of the same adapter does, with near-equal actions."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import StageError
from pipeline.stages import evaluate
from pipeline.policy import synthetic as synth

pytest.importorskip("onnxruntime")
pytest.importorskip("onnx")


def _params(**kw):
    return evaluate.EvaluateParams(**{"env": "toy", "image_size": 32, "horizon": 14, "trials": 8, "record_trials": 2,
                                      "record_size": 16, **kw})


@pytest.mark.parametrize("execution", ["ensemble", "replay"])
def test_onnx_evaluation_equals_torch_trial_for_trial(goal_policy, execution):
    base, ad, goal = goal_policy
    demo = synth.episode(9, kind="hand", task="right")
    inputs = {"base": base, "adapter": ad, "demo": demo, "goal": goal}
    torch_ev = evaluate.run(_params(execution=execution), inputs)
    onnx_ev = evaluate.run(_params(execution=execution, policy="onnx"), inputs)
    t, o = torch_ev.arrays, onnx_ev.arrays
    assert np.array_equal(t["seed"], o["seed"])
    assert np.array_equal(t["success"], o["success"]) and np.array_equal(t["steps"], o["steps"])
    assert np.allclose(t["progress"], o["progress"], atol=1e-4)
    for i in range(2):
        assert np.abs(t[f"rollout/{i}/action"] - o[f"rollout/{i}/action"]).max() < 1e-4
    assert onnx_ev.meta["runtime"] == "onnx" and "runtime" not in torch_ev.meta
    assert onnx_ev.meta["method"] == torch_ev.meta["method"] == "hand"
    assert onnx_ev.meta["goal_colour_bin"] == goal.meta["colour_bin"]


def test_onnx_evaluation_needs_the_adapter_and_the_goal(goal_policy):
    base, ad, _ = goal_policy
    demo = synth.episode(9, kind="hand", task="right")
    with pytest.raises(StageError, match="policy='onnx' needs an 'adapter'"):
        evaluate.run(_params(policy="onnx"), {"base": base, "demo": demo})
    with pytest.raises(StageError, match="no `goal` input"):
        evaluate.run(_params(policy="onnx"), {"base": base, "adapter": ad, "demo": demo})
