"""Retrieval methods on a toy world where the answer is known (pipeline.retrieval.synthetic)."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.retrieval import labels as L
from pipeline.retrieval import synthetic as S
from pipeline.stages import index as I
from pipeline.stages import retrieve as R


@pytest.fixture(scope="module")
def world():
    rng = np.random.default_rng(0)
    plays = {f"play{i:02d}": S.play_log(rng, 30) for i in range(8)}
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": p[0], "embed": p[1]}) for lid, p in plays.items()}
    index = I.in_memory(parts)
    return plays, index, {lid: p[3] for lid, p in plays.items()}, parts


def _relevant(out, gt_play, task: str) -> int:
    n = 0
    for li, (a, b) in zip(out.arrays["log_index"], out.arrays["window"]):
        gt = gt_play[out.meta["log_ids"][li]]
        n += L.window_label(L.task_ids(gt), gt.meta["labels"], int(a), int(b)) == task
    return n


@pytest.mark.parametrize("task", range(len(S.TASKS)))
def test_hand_retrieves_the_demonstrated_task(world, task):
    plays, index, gt_play, parts = world
    hp = S.hand_demo(np.random.default_rng(100 + task), (task,))
    inp = {"paths": hp[0], "embed": hp[1], "segment": hp[2], "index": index, "parts": parts, "gt_play": gt_play, "gt_hand": hp[3]}
    got = {m: R.run(R.RetrieveParams(method=m), inp) for m in ("hand", "random", "oracle")}
    rel = {m: _relevant(out, gt_play, S.TASKS[task]) for m, out in got.items()}
    assert rel["hand"] >= 22 and rel["oracle"] == 25 and rel["random"] < rel["hand"] - 8, rel


def test_window_maps_path_steps_to_frames(world):
    """A play segment fed back as the demo must come back as exactly its own frame window."""
    plays, index, _, parts = world
    paths, embed = plays["play03"][0], plays["play03"][1]
    s = 5
    a, b = paths.arrays["bounds"][s]
    o0, o1 = paths.arrays["offsets"][s : s + 2]
    from schemas.artefact import Artefact

    demo_paths = Artefact("paths", 1, {"rel_xy": paths.arrays["rel_xy"][o0:o1], "offsets": np.array([0, o1 - o0]),
                                       "bounds": np.array([[0, b - a]])}, {})
    demo_emb = Artefact("embedding", 1, {"emb": embed.arrays["emb"][a:b]}, {})
    for m in ("hand", "hand_no_vf"):
        out = R.run(R.RetrieveParams(method=m, k=3), {"paths": demo_paths, "embed": demo_emb, "index": index, "parts": parts})
        assert out.arrays["cost"][0] == 0.0
        assert out.meta["log_ids"][out.arrays["log_index"][0]] == "play03"
        assert out.arrays["window"][0].tolist() == [a, b]
    out = R.run(R.RetrieveParams(method="strap", k=3), {"paths": demo_paths, "embed": demo_emb, "index": index, "parts": parts})
    assert out.arrays["window"][0].tolist() == [a, b] and out.arrays["cost"][0] < 1e-2
