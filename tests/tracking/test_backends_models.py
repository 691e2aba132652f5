"""Model backends without real weights: Molmo's answer parser and loading errors, and the
cotracker3 loading path against a fake torch-hub folder and checkpoint written here."""
from __future__ import annotations

import textwrap

import numpy as np
import pytest

from pipeline.stages import point, track
from pipeline.tracking import PointerError, TrackerError, get_tracker
from pipeline.tracking.molmo import PROMPTS, parse_point
from pipeline.tracking.synthetic import episode


@pytest.mark.parametrize("answer, xy", [
    ('<point x="61.5" y="40.4" alt="robot gripper">robot gripper</point>', (61.5 * 1.28 - 0.5, 40.4 * 1.28 - 0.5)),
    (' <points x1="10.0" y1="20" x2="50" y2="60" alt="hand">hand</points>', (12.8 - 0.5, 25.6 - 0.5)),
    ('<point y="25" x="75">', None),  # y before x: not Molmo's format -> must not be misread
])
def test_parse_molmo_point(answer, xy):
    if xy is None:
        with pytest.raises(PointerError):
            parse_point(answer, 128, 128)
    else:
        assert parse_point(answer, 128, 128) == pytest.approx(xy)


@pytest.mark.parametrize("answer", ["I cannot see a gripper.", "", '<point x="abc" y="1">', '<point x="120" y="5">'])
def test_unparsable_molmo_answer_is_an_error(answer):
    with pytest.raises(PointerError, match="Molmo"):
        parse_point(answer, 128, 128)


def test_molmo_prompts_are_the_papers():
    assert PROMPTS == {"play": "Point to the robot gripper", "hand": "Point at the center of the hand"}
    p = point.PointParams(backend="molmo")
    assert (p.prompt_play, p.prompt_hand) == (PROMPTS["play"], PROMPTS["hand"])


def test_molmo_without_weights_folder_says_how_to_fix(tmp_path):
    ep, _, _ = episode("play", T=4)
    with pytest.raises(PointerError, match="molmo_dir"):
        point.run(point.PointParams(backend="molmo", molmo_dir=str(tmp_path)), {"episode": ep})


HUBCONF = textwrap.dedent('''
    import torch

    class _Model(torch.nn.Module):
        def __init__(self):
            super().__init__()
            self.shift = torch.nn.Parameter(torch.zeros(2))

    class Predictor(torch.nn.Module):
        """Mimics CoTrackerPredictor: tracks (B, T, N, 2) px, visibility (B, T, N) bool."""
        def __init__(self):
            super().__init__()
            self.model = _Model()

        def forward(self, video, queries=None, backward_tracking=False):
            B, T = video.shape[:2]
            assert backward_tracking and queries.shape == (1, 1, 3)
            tracks = queries[:, None, :, 1:].repeat(1, T, 1, 1) + self.model.shift  # (B, T, N, 2)
            tracks = tracks + torch.arange(T, dtype=torch.float32)[None, :, None, None] - queries[0, 0, 0]
            vis = torch.ones(B, T, 1, dtype=torch.bool)
            vis[:, 0] = False
            return tracks, vis

    def cotracker3_offline(pretrained=True, **kw):
        assert not pretrained, "the backend must not download"
        return Predictor()
''')


def test_cotracker3_loads_local_hub_and_checkpoint(tmp_path):
    import torch

    src = tmp_path / "co-tracker"
    src.mkdir()
    (src / "hubconf.py").write_text(HUBCONF)
    ckpt = tmp_path / "scaled_offline.pth"
    torch.save({"shift": torch.tensor([0.25, -0.5])}, ckpt)  # a plain state dict (weights_only loads it)
    ep, _, _ = episode("play", T=6)
    p = track.TrackParams(backend="cotracker3", cotracker_src=str(src), cotracker_ckpt=str(ckpt))
    from schemas.artefact import Artefact

    pt = Artefact("point", 1, {}, {"frame": 3, "x_px": 40.5, "y_px": 50.5, "camera": "external"})
    tr = track.run(p, {"episode": ep, "point": pt})
    xy, vis = tr.arrays["xy_px"], tr.arrays["visible"]
    assert not vis[0] and vis[1:].all()
    np.testing.assert_allclose(xy[3], [40.5, 50.5])  # the query frame is the query point
    np.testing.assert_allclose(xy[4], [40.5 + 1 + 0.25, 50.5 + 1 - 0.5], atol=1e-5)  # checkpoint was applied
    np.testing.assert_allclose(xy[0], xy[1])  # lost first frame: held from the nearest visible


def test_cotracker3_missing_source_says_how_to_fix(tmp_path):
    tr = get_tracker("cotracker3")(track.TrackParams(backend="cotracker3", cotracker_src=str(tmp_path)))
    with pytest.raises(TrackerError, match="hubconf.py"):
        tr.track(np.zeros((2, 8, 8, 3), np.uint8), 0, (1.0, 1.0))
