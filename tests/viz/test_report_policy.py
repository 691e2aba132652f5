"""report_policy's recording holds every evaluation's rollouts and per-trial success and progress;
an evaluation recorded for a demo joins that demo's journey under its node's root."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.stages import evaluate, finetune, pretrain, report_policy
from pipeline.policy import synthetic as synth
from pipeline.policy import toyenv  # noqa: F401 - registers env "toy"
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture


@pytest.fixture(scope="module")
def evaluations():
    eps = synth.play_set(3)
    base = pretrain.run(pretrain.PretrainParams(**synth.TINY, steps=10, batch=8), {"episodes": eps})
    ad = finetune.run(finetune.FinetuneParams(steps=5, batch=8), {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps})
    p = evaluate.EvaluateParams(env="toy", image_size=32, horizon=8, trials=3, record_size=16, record_trials=2)
    demo = synth.episode(9, kind="hand", task="right")
    ev = evaluate.run(p, {"base": base, "adapter": ad, "demo": demo})
    ev_base = evaluate.run(evaluate.EvaluateParams(**{**p.__dict__, "policy": "base"}), {"base": base, "demo": demo})
    return p, {"evaluate_hand": {"d" * 64: ev}, "evaluate_base": {"d" * 64: ev_base}}


def _read(rrd: bytes, tmp_path):
    from rerun.chunk import RrdReader

    f = tmp_path / "r.rrd"
    f.write_bytes(rrd)
    r = RrdReader(str(f))
    values = {}
    for chunk in r.store().stream():
        rb = chunk.to_record_batch()
        for name in rb.schema.names:
            if name.startswith(("BarChart:values",)):
                values[chunk.entity_path] = np.asarray(rb.column(name).to_pylist()[0][0]["buffer"])
    return r, set(r.store().schema().entity_paths()), values


def test_report_policy_records_rollouts_and_per_trial_scores(evaluations, tmp_path):
    from viz import record

    _, inputs = evaluations
    rep = report_policy.run(report_policy.ReportPolicyParams(plot=True), inputs)
    rrd = record("report_policy", report_policy.ReportPolicyParams(), inputs, rep, title="dataset", node="report_policy")
    r, paths, values = _read(rrd, tmp_path)
    assert r.recordings()[0].application_id == "hand_report_policy" and r.blueprints()
    assert {"/report_policy/table", "/report_policy/plot"} <= paths
    for method in ("hand", "base"):
        ev = inputs[f"evaluate_{method}"]["d" * 64]
        root = f"/report_policy/right/{method}"
        assert {f"{root}/trial_0/external", f"{root}/trial_1/external", f"{root}/summary"} <= paths, method
        assert f"{root}/trial_2/external" not in paths  # only record_trials rollouts keep frames
        np.testing.assert_allclose(values[f"{root}/per_trial/progress"], ev.arrays["progress"])
        np.testing.assert_array_equal(values[f"{root}/per_trial/success"], ev.arrays["success"].astype(float))


def test_evaluation_joins_the_demo_journey(evaluations, tmp_path):
    from viz import JOURNEY_APP, journey_id, record

    p, inputs = evaluations
    ev = inputs["evaluate_hand"]["d" * 64]
    rrd = record("evaluate", p, {}, ev, title="demo", node="evaluate.hand", log_id="d" * 64)
    r, paths, values = _read(rrd, tmp_path)
    (entry,) = r.recordings()
    assert (entry.application_id, entry.recording_id) == (JOURNEY_APP, journey_id("d" * 64))
    assert {"/evaluate.hand/trial_0/external", "/evaluate.hand/trial_0/action/0"} <= paths
    np.testing.assert_allclose(values["/evaluate.hand/per_trial/progress"], ev.arrays["progress"])
    steps = [c for c in r.store().stream() if c.entity_path == "/evaluate.hand/trial_0/external" and not c.is_static]
    assert steps and all("rollout_step" in c.timeline_names for c in steps)
    assert sum(c.num_rows for c in steps) == len(ev.arrays["rollout/0/frames/external"])


def test_a_second_base_gets_its_own_rollouts_in_the_recording(evaluations, tmp_path):
    """[run] bases: evaluate_hand.b1 (pretraining seed 1) is recorded beside base 0's, not over it."""
    from viz import record

    _, inputs = evaluations
    two = {**inputs, "evaluate_hand.b1": inputs["evaluate_hand"]}
    rep = report_policy.run(report_policy.ReportPolicyParams(plot=False), two)
    rrd = record("report_policy", report_policy.ReportPolicyParams(), two, rep, title="dataset", node="report_policy")
    _, paths, _ = _read(rrd, tmp_path)
    assert {"/report_policy/right/hand/trial_0/external", "/report_policy/right/hand.b1/trial_0/external"} <= paths


def test_a_sequenced_cue_shows_its_subtask_cue_and_switch_signal_on_the_rollout_timeline(evaluations, tmp_path):
    """Issue 27: a long-horizon evaluation's journey has, per rollout step, the cue on each view, the
    active sub-trajectory and the sequencer's switch signal."""
    from viz import record

    p, inputs = evaluations
    ev = inputs["evaluate_hand"]["d" * 64]
    n = len(ev.arrays["rollout/0/action"])
    k = (np.arange(n) >= n // 2).astype(np.int32)
    traced = type(ev)(ev.schema, ev.version, {**ev.arrays, "rollout/0/cue": np.full((n, 2), 0.5, np.float32),
                                              "rollout/0/subtask": k, "rollout/0/switch_signal": np.linspace(1, 0, n)},
                      ev.meta)
    rrd = record("evaluate", p, {}, traced, title="demo", node="evaluate.hand", log_id="d" * 64)
    r, paths, _ = _read(rrd, tmp_path)
    assert {"/evaluate.hand/trial_0/external/cue", "/evaluate.hand/trial_0/subtask",
            "/evaluate.hand/trial_0/switch_signal"} <= paths
    sub = [c for c in r.store().stream() if c.entity_path == "/evaluate.hand/trial_0/subtask"]
    assert sum(c.num_rows for c in sub) == n and all("rollout_step" in c.timeline_names for c in sub)
    assert "/evaluate.hand/trial_1/subtask" not in paths  # trial 1 kept frames, but no sequenced cue
