"""A tiny goal-reading base and adapter (trained a few steps on synthetic play), and its exported file."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.embedding.objects import colour_bins
from pipeline.policy.goal import GOAL_KEY
from schemas.artefact import Artefact
from pipeline.policy import synthetic as synth
from pipeline.policy import toyenv  # noqa: F401 - registers env "toy"
from tests.policy.synth import one_torch_thread  # noqa: F401 - autouse fixture

GREEN_BIN = int(colour_bins(np.full((1, 1, 3), (0, 255, 0), np.uint8))[0, 0])  # the synthetic square's colour


def play_goal(ep: Artefact) -> Artefact:
    """A play log's goal cue: where its square is, (x, y) / size (what stage goal would find)."""
    return Artefact("goal", 1, {GOAL_KEY: ep.arrays["joint_pos_rad"][:, :2].astype(np.float32)},
                    {"goal": "touch_colour", "kind": "play", "camera": "external"})


@pytest.fixture(scope="session")
def goal_policy():
    """-> (base, adapter, the demo's goal artefact): the base reads target_px, the adapter has encoder LoRA."""
    from pipeline.stages import finetune, pretrain

    eps = synth.play_set(3)
    goals = {lid: play_goal(ep) for lid, ep in eps.items()}
    base = pretrain.run(pretrain.PretrainParams(**{**synth.TINY, "goal": "touch_colour"}, steps=10, batch=8),
                        {"episodes": eps, "goals": goals})
    ad = finetune.run(finetune.FinetuneParams(steps=5, batch=8, encoder_lora=True),
                      {"base": base, "retrieved": synth.retrieved(eps), "episodes": eps, "goals": goals})
    demo_goal = Artefact("goal", 1, {}, {"kind": "hand", "colour_bin": GREEN_BIN, "anchor": [0.3, 0.6],
                                         "camera": "external"})
    return base, ad, demo_goal


@pytest.fixture(scope="session")
def onnx_file(goal_policy, tmp_path_factory):
    """The adapter exported as the evaluate stage's "onnx" policy exports it (toy env at 32 px)."""
    pytest.importorskip("onnx")
    from pipeline.export.onnx import export_onnx, runtime_meta
    from pipeline.policy.io import load_policy
    from pipeline.policy.merge import merge_lora
    from pipeline.stages.evaluate import EvaluateParams

    base, ad, goal = goal_policy
    model, norm = load_policy(base, ad)
    meta = {"task": "right", **runtime_meta(base.meta, goal.meta, EvaluateParams(env="toy", image_size=32))}
    return export_onnx(merge_lora(model), norm, tmp_path_factory.mktemp("onnx") / "policy.onnx", meta)
