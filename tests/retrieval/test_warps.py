"""View warps and the visual-filter fallback: family, strength, and retrieval under a squeezed view."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import ConfigError
from pipeline.retrieval import synthetic as S
from pipeline.retrieval.methods import filtered
from pipeline.retrieval.scoring import n_relevant
from pipeline.retrieval.visual import visual_cost, visual_costs
from pipeline.retrieval.warps import apply, strength, warp_family
from pipeline.stages import index as I
from pipeline.stages import retrieve as R
from schemas.artefact import Artefact


def test_family_is_every_combination_identity_first():
    A = warp_family((0.5, 1.0), (0.6, 1.0, 1.6), (0.0, 0.3))
    assert A.shape == (2 * 3 * 2, 2, 2)  # the identity is one of the combinations: not added twice
    np.testing.assert_allclose(A[0], np.eye(2))
    assert warp_family((), (), ()).shape == (1, 2, 2)  # empty = the paper: identity only
    s = strength(A)
    assert s[0] == 0 and (s[1:] > 0).all()
    np.testing.assert_allclose(strength(warp_family((), (2.0,), ()))[1], np.log(2.0))
    np.testing.assert_allclose(strength(warp_family((), (), (), (30.0,)))[1], 1.0, atol=1e-9)  # 30 deg = 1
    q = np.array([[1.0, 2.0], [0.5, -1.0]], np.float32)
    np.testing.assert_allclose(apply(q, np.array([[1.0, 0.0], [0.5, 2.0]])), [[1.0, 4.5], [0.5, -1.75]])


def test_fallback_skips_an_unsure_filter():
    rng = np.random.default_rng(0)
    sharp = np.concatenate([np.full(10, 0.1), rng.uniform(1.0, 2.0, 90)])  # 10 clear winners
    flat = rng.uniform(1.0, 1.1, 100)  # the filter cannot tell segments apart (a new scene)
    assert sorted(filtered(sharp, 10, 0.2).tolist()) == list(range(10))
    assert len(filtered(flat, 10, 0.2)) == 100  # unsure: every segment goes on to S-DTW
    assert len(filtered(flat, 10, 0.0)) == 10  # 0 = always filter (the paper)


def test_batched_visual_cost_matches_the_single_one():
    rng = np.random.default_rng(1)
    hf, hl, pf, pl = rng.normal(size=(3, 8)), rng.normal(size=(3, 8)), rng.normal(size=(50, 8)), rng.normal(size=(50, 8))
    got = visual_costs(hf, hl, pf.astype(np.float32), pl.astype(np.float32), 0.5)
    for q in range(3):
        np.testing.assert_allclose(got[q], visual_cost(hf[q], hl[q], pf, pl, 0.5), rtol=1e-4, atol=1e-4)


def _squeezed(paths: Artefact, y_scale: float) -> Artefact:
    rel = paths.arrays["rel_xy"].copy()
    rel[:, 1] *= y_scale  # the demo seen from a camera that foreshortens the vertical axis
    return Artefact(paths.schema, paths.version, {**paths.arrays, "rel_xy": rel}, paths.meta)


def test_warps_recover_retrieval_from_a_squeezed_view():
    rng = np.random.default_rng(5)
    plays = {f"p{i:02d}": S.play_log(rng, 20) for i in range(12)}
    parts = {lid: I.run_part(I.IndexPartParams(), {"paths": p[0], "embed": p[1]}) for lid, p in plays.items()}
    index = I.in_memory(parts)
    gt_play = {lid: p[3] for lid, p in plays.items()}
    plain, warped = [], []
    for task in range(4):
        paths, emb, seg, gt = S.hand_demo(np.random.default_rng(50 + task), (task,))
        inputs = {"paths": _squeezed(paths, 0.4), "embed": emb, "segment": seg, "index": index, "parts": parts}
        base = dict(method="hand_no_vf", k=10, resample_step=0.0)
        plain.append(n_relevant(R.run(R.RetrieveParams(**base), inputs), gt_play, gt, 10))
        w = R.RetrieveParams(**base, warp_y_scale=(0.4, 1.0, 2.5), warp_penalty=0.05)
        warped.append(n_relevant(R.run(w, inputs), gt_play, gt, 10))
    assert sum(warped) > sum(plain), (plain, warped)


@pytest.mark.parametrize("bad", [{"warp_y_scale": (0.0,)}, {"warp_x_scale": (5.0,)}, {"warp_shear": (3.0,)},
                                 {"warp_rot_deg": (120.0,)}, {"warp_penalty": -1}, {"vf_min_gap": 1.0}])
def test_bad_warp_params(bad):
    with pytest.raises(ConfigError):
        R.RetrieveParams(**bad)
