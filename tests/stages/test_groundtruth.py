"""groundtruth: /sim/ topics -> arrays aligned to camera frames; none -> empty; bad input -> LogError."""
from __future__ import annotations

import numpy as np
import pytest

from pipeline.errors import LogError
from pipeline.logs.synthetic import synthetic_play
from pipeline.logs.write import write_mcap
from pipeline.logs.encodings import write_rosbag2
from pipeline.stage import RawLog
from pipeline.stages import groundtruth as gt
from schemas.layouts import GROUNDTRUTH


def _run(path, **kw):
    return gt.run(gt.GroundtruthParams(**kw), {"raw": RawLog(path, "c" * 64, "play")})


@pytest.mark.parametrize("writer", ["mcap", "rosbag2"])
def test_sim_topics_become_arrays(tmp_path, writer):
    b = synthetic_play(seed=4, n_frames=9, width=32, height=32, cameras=("external", "over_shoulder"))
    b.sim["px/external"][3] = np.nan  # "not defined" passes through
    path = write_mcap(tmp_path / "p.mcap", b) if writer == "mcap" else write_rosbag2(tmp_path / "p", b)
    art = _run(path)
    assert (art.schema, art.version) == (GROUNDTRUTH.name, GROUNDTRUTH.version)
    assert set(art.meta) == set(GROUNDTRUTH.meta)
    assert art.meta["names"] == sorted(b.sim) and art.meta["labels"] == b.sim_labels
    assert art.meta["scene"] == b.extra["scene"]
    np.testing.assert_array_equal(art.arrays["t_ns"], b.t_ns)
    for name, want in b.sim.items():
        got = art.arrays[name]
        assert got.dtype == np.float32 and got.shape == (9, want.reshape(9, -1).shape[1])
        np.testing.assert_allclose(got, want.reshape(9, -1), rtol=1e-6)
    assert np.isnan(art.arrays["px/external"][3]).all()


def test_log_without_sim_is_empty_not_an_error(tmp_path):
    b = synthetic_play(seed=1, n_frames=4, width=16, height=16)
    b.sim, b.sim_labels, b.extra = {}, [], {}
    art = _run(write_mcap(tmp_path / "real.mcap", b))
    assert art.arrays == {} and art.meta["names"] == [] and art.meta["labels"] == []
    assert len(art.to_bytes()) > 0


def test_ground_truth_aligned_to_frame_times(tmp_path):
    """A /sim/ topic at its own rate is sampled at the nearest camera frame time."""
    b = synthetic_play(seed=2, n_frames=6, width=16, height=16)
    b.sim = {"task_id": np.arange(6, dtype=np.float64)}
    p = write_mcap(tmp_path / "p.mcap", b)
    art = _run(p)
    np.testing.assert_array_equal(art.arrays["task_id"][:, 0], np.arange(6))


def test_bad_input(tmp_path):
    b = synthetic_play(seed=2, n_frames=6, width=16, height=16)
    b.t_ns = b.t_ns.copy()
    b.t_ns[2] = b.t_ns[1]
    p = write_mcap(tmp_path / "dup.mcap", b)
    with pytest.raises(LogError, match=r"dup.mcap, topic /camera/external/image/compressed, message #2.*duplicate"):
        _run(p)
    b = synthetic_play(seed=2, n_frames=6, width=16, height=16)
    with pytest.raises(LogError, match=r"missing topic for role 'camera.wrist'"):
        _run(write_mcap(tmp_path / "ok.mcap", b), camera="wrist")


def test_recordings(tmp_path):
    """ingest and groundtruth each give a Rerun recording (with or without /sim/ data)."""
    from pipeline.stages import ingest
    from viz import record

    b = synthetic_play(seed=3, n_frames=5, width=16, height=16)
    p = write_mcap(tmp_path / "p.mcap", b)
    raw = {"raw": RawLog(p, "c" * 64, "play")}
    art = _run(p)
    assert record("groundtruth", gt.GroundtruthParams(), raw, art, title="p")[:4] == b"RRF2"
    empty = type(art)("groundtruth", 1, {}, {"names": [], "labels": []})
    assert record("groundtruth", gt.GroundtruthParams(), raw, empty, title="e")[:4] == b"RRF2"
    ep = ingest.run(ingest.IngestParams(width=16, height=16), raw)
    rrd = record("ingest", ingest.IngestParams(), raw, ep, title="p")
    assert rrd[:4] == b"RRF2"
    (tmp_path / "p.rrd").write_bytes(rrd)
    import shutil
    import subprocess
    import sys
    from pathlib import Path

    rerun = shutil.which("rerun") or str(Path(sys.executable).parent / "rerun")
    out = subprocess.run([rerun, "rrd", "print", str(tmp_path / "p.rrd")], capture_output=True, text=True,
                         timeout=300).stdout
    assert "with 5 rows" in out and "/camera/external - data columns: [EncodedImage:blob]" in out
    for entity in ("/ingest/joints/position_rad/joint1", "/ingest/joints/velocity_rad_s/joint6", "/ingest/action/a6"):
        assert f"{entity} - data columns: [Scalars:scalars]" in out, entity
    assert "BlueprintActivationCommand" in out and "make_default: true" in out  # a default blueprint
