"""report_tracking: known errors and boundaries give known figures, per log kind."""
from __future__ import annotations

import json

import numpy as np
import pytest

from pipeline.config import build
from pipeline.errors import ConfigError
from pipeline.stages import report_tracking as rt
from pipeline.tracking.scoring import log_kind, match_boundaries, true_switches
from schemas.artefact import Artefact


def _logs(kind, scene, err_px, T=20, bounds=((0, 20),), prim=None):
    gt_px = np.stack([np.arange(T), np.full(T, 5.0)], 1).astype(np.float32)
    vis = np.ones((T, 1), np.float32)
    vis[0] = 0  # frame 0 not visible: never scored
    xy = gt_px.copy()
    xy[:, 0] += np.asarray(err_px, np.float32)
    xy[0] += 1000
    arrays = {"px/external": gt_px, "visible/external": vis}
    if prim is not None:
        arrays["primitive_index"] = np.asarray(prim, np.float32)[:, None]
    tr = Artefact("track", 1, {"xy_px": xy, "visible": np.ones(T, bool)}, {"camera": "external", "kind": kind})
    seg = Artefact("segment", 1, {"bounds": np.asarray(bounds, np.int64)}, {})
    gt = Artefact("groundtruth", 1, arrays, {"scene": scene})
    pt = Artefact("point", 1, {}, {"frame": 10, "x_px": float(xy[10, 0]), "y_px": float(xy[10, 1])})
    return tr, seg, gt, pt


def test_report_figures():
    prim = [0] * 6 + [-1] * 3 + [1] * 6 + [-1] * 2 + [2] * 3  # switches at 7 and 15
    logs = {
        "p1": _logs("play", {}, np.linspace(0, 4, 20), bounds=[[0, 7], [7, 14], [14, 20]], prim=prim),
        "h1": _logs("hand", {"ood": False, "camera_shift_deg": 0.0}, 0.5),
        "h2": _logs("hand", {"camera_shift_deg": 20.0}, 2.0),
        "h3": _logs("hand", {"ood": True}, 5.0),
    }
    inputs = {name: {k: v[i] for k, v in logs.items()} for i, name in enumerate(("track", "segment", "groundtruth", "point"))}
    art = rt.run(rt.ReportTrackingParams(plot=True), inputs)
    rep = art.meta["json"]
    json.dumps(rep, allow_nan=False)
    play = rep["per_kind"]["play"]
    e = np.linspace(0, 4, 20)[1:]
    assert play["n_frames"] == 19 and play["median_px"] == pytest.approx(np.median(e), abs=1e-3)
    assert play["within_3px"] == pytest.approx((e <= 3).mean(), abs=1e-4)
    assert rep["per_kind"]["hand"]["median_px"] == 0.5 and rep["per_kind"]["hand"]["within_3px"] == 1.0
    assert rep["per_kind"]["hand"]["debiased_median_px"] == 0.0  # a constant offset only
    assert rep["per_kind"]["hand_shifted"]["median_px"] == 2.0 and rep["per_kind"]["hand_ood"]["within_3px"] == 0.0
    assert rep["boundary_f1"] == pytest.approx(2 * 2 / (2 * 2 + 0 + 0))  # cuts 7, 14 vs switches 7, 15
    assert rep["play"]["median_px"] == play["median_px"]  # flat access too
    assert "| hand_ood | 1 |" in art.meta["markdown"] and art.arrays["png"][:4].tobytes() == b"\x89PNG"


def test_scoring_helpers():
    assert true_switches(np.array([-1, 0, 0, -1, -1, 1, 1, 2, 2, -1])) == [4, 7]
    assert match_boundaries([3, 10, 30], [4, 12, 20], 2) == (2, 1, 1)
    assert log_kind("play", {"ood": True}) == "play"
    assert log_kind("hand", {"kind": "hand_ood"}) == "hand_ood"
    assert log_kind("hand", {"shift_deg": -10}) == "hand_shifted"
    assert log_kind("hand", {}) == "hand"


def test_logs_without_groundtruth_are_skipped_and_bad_params():
    tr, seg, _, pt = _logs("play", {}, 0.0)
    art = rt.run(rt.ReportTrackingParams(), {"track": {"a" * 64: tr}, "segment": {}, "groundtruth": {}, "point": {}})
    assert art.meta["json"]["skipped_logs"] == ["a" * 12] and art.meta["json"]["per_kind"]["play"]["n_frames"] == 0
    with pytest.raises(ConfigError, match="tol_steps"):
        build(rt.ReportTrackingParams, {"tol_steps": -1})


def test_hand_report_tracking_json_end_to_end(hand, capsys):
    """ingest -> groundtruth/point/track/segment -> report, through the CLI, on synthetic logs."""
    from tests.conftest import write_hand, write_play

    write_play(hand.play, 2, n_frames=24, width=128, height=128)  # 128 px: the episode's own size
    write_hand(hand.handdir, 1, n_frames=18, width=128, height=128)
    capsys.readouterr()
    assert hand("report", "tracking", "--json", "--play", str(hand.play), "--hand", str(hand.handdir),
                "--out", str(hand.root / "reports")) == 0
    rep = json.loads(capsys.readouterr().out.strip().splitlines()[-1])
    assert rep["play"]["n_logs"] == 2 and rep["hand"]["n_logs"] == 1
    assert rep["play"]["median_px"] < 1.5 and rep["hand"]["median_px"] < 1.5  # synthetic discs
    assert rep["boundary_f1"] is not None and (hand.root / "reports" / "tracking.md").is_file()
