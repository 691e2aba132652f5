"""One Rerun journey per log: every stage of a log writes into one recording id, and `hand view LOG`
merges them into one .rrd that Rerun's own reader (rerun.chunk.RrdReader) reads back."""
from __future__ import annotations

from pathlib import Path

import pytest

from tests.conftest import write_hand, write_play

STAGES = ("ingest", "point", "track", "segment", "paths", "embed", "retrieve.hand")
# entities each stage adds to the journey (absolute: /camera/<name> is shared by ingest, point and track)
ENTITIES = {
    "ingest": ("/camera/external", "/ingest/summary"),
    "point": ("/camera/external/query", "/point/query_frame"),
    "track": ("/camera/external/track", "/camera/external/point", "/track/plot/x_px"),
    "segment": ("/segment/timeline/segment_index", "/segment/events"),
    "paths": ("/paths/paths/segment_000", "/paths/steps/dx"),
    "embed": ("/embed/embedding", "/embed/distance/to_first"),
    "retrieve.hand": ("/retrieve.hand/hand/query_0", "/retrieve.hand/match/0", "/retrieve.hand/weights"),
}


def _reader(path):
    from rerun.chunk import RrdReader

    return RrdReader(str(path))


def _view(hand, capsys, name: str, out: Path) -> Path:
    capsys.readouterr()
    assert hand("view", "--print", "--out", str(out), name) == 0
    return Path(capsys.readouterr().out.strip())


@pytest.fixture
def run_store(hand):
    write_play(hand.play, 2)
    write_hand(hand.handdir, 1)
    assert hand("run", *STAGES, viz=True) == 0
    return hand


def _log_id(hand, name: str) -> str:
    st = hand.status_json("ingest")["ingest"]
    return next(v["log"] for k, v in st.items() if k.startswith(name + "@"))


def test_view_log_merges_every_stage_into_one_recording(run_store, capsys, tmp_path):
    from viz import JOURNEY_APP, journey_id

    hand = run_store
    path = _view(hand, capsys, "hand_000.mcap", tmp_path / "rec")
    assert path.name.startswith("journey-hand_000.mcap-")
    r = _reader(path)
    (rec,) = r.recordings()  # one recording, not one per stage
    log_id = _log_id(hand, "hand_000.mcap")
    assert (rec.application_id, rec.recording_id) == (JOURNEY_APP, journey_id(log_id))
    assert len(r.blueprints()) == 1  # the journey blueprint
    store = r.store()
    paths = set(store.schema().entity_paths())
    for stage, ents in ENTITIES.items():
        for e in ents:
            assert e in paths, (stage, e)
    timelines = {}
    for chunk in store.stream():
        if not chunk.is_static:
            timelines.setdefault(chunk.entity_path, set()).update(chunk.timeline_names)
    for e in ("/camera/external", "/camera/external/point", "/track/plot/x_px", "/segment/timeline/boundary",
              "/embed/distance/to_last"):
        assert "frame" in timelines[e], e  # one timeline for frames, track, segments and embeddings


def test_each_stage_records_into_the_log_recording_id(run_store):
    from stores import open_store
    from viz import journey_id

    st = open_store(str(run_store.store))
    seen: dict[str, set] = {}
    for _, rec in st.iter_records():
        if rec.get("log") and "recording" in rec["objects"]:
            import tempfile

            with tempfile.NamedTemporaryFile(suffix=".rrd") as f:
                f.write(st.get(rec["objects"]["recording"]))
                f.flush()
                (entry,) = _reader(f.name).recordings()
            seen.setdefault(rec["log"], set()).add(entry.recording_id)
            assert entry.recording_id == journey_id(rec["log"]), rec["node"]
    assert len(seen) == 3 and all(len(ids) == 1 for ids in seen.values())  # 2 play logs + 1 hand demo


def test_view_takes_name_path_label_or_id(run_store, capsys, tmp_path):
    hand = run_store
    out = tmp_path / "rec"
    by_name = _view(hand, capsys, "hand_000.mcap", out)
    log_id = _log_id(hand, "hand_000.mcap")
    for name in (str(hand.handdir / "hand_000.mcap"), "hand_000", f"hand_000.mcap@{log_id[:8]}", log_id[:10]):
        assert _view(hand, capsys, name, out) == by_name, name
    play = _view(hand, capsys, "play_001.mcap", out)  # a play log's journey: no retrieval, an index part
    paths = set(_reader(play).store().schema().entity_paths())
    assert "/camera/external/track" in paths and not any(p.startswith("/retrieve") for p in paths)
    assert any(p.startswith("/index_part/") for p in paths)


def test_view_key_adds_the_log_frames(run_store, capsys, tmp_path):
    hand = run_store
    st = hand.status_json("track")["track"]
    key = next(v["key"] for k, v in st.items() if k.startswith("hand_000.mcap@"))
    path = _view(hand, capsys, key[:12], tmp_path / "rec")
    assert path.name.startswith("track-")
    paths = set(_reader(path).store().schema().entity_paths())
    assert {"/camera/external", "/camera/external/track", "/track/plot/x_px"} <= paths
    assert not any(p.startswith("/embed") for p in paths)  # only the frames are added, not the whole journey


def test_view_ambiguous_log_name_is_an_error(hand, capsys, tmp_path):
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    write_play(hand.play, 1)
    write_mcap(hand.play / "sub" / "play_000.mcap", synthetic_play(seed=7, n_frames=10, width=32, height=32))
    assert hand("run", "ingest", viz=True) == 0
    capsys.readouterr()
    assert hand("view", "--print", "--out", str(tmp_path), "play_000.mcap") == 1
    assert "names 2 logs" in capsys.readouterr().err
