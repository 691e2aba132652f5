"""Damaged bags (any container) give a LogError naming the bag and a fix, never a crash."""
from __future__ import annotations

import pytest

from pipeline.errors import LogError
from pipeline.logs.synthetic import synthetic_play
from pipeline.logs.encodings import write_rosbag1, write_rosbag2
from pipeline.stage import RawLog
from pipeline.stages import ingest


def _cut(p, keep=0.5):
    data = p.read_bytes()
    p.write_bytes(data[: int(len(data) * keep)])


def ros1_truncated(d, b):
    p = write_rosbag1(d / "a.bag", b)
    _cut(p)
    return p, r"a.bag: unreadable bag .*damaged.*Fix: .*rosbag reindex"


def db3_truncated(d, b):
    p = write_rosbag2(d / "b", b)
    _cut(p / "b.db3", 0.1)
    return p, r"b: unreadable bag .*malformed"


def mcap_bag_truncated(d, b):
    p = write_rosbag2(d / "c", b, storage="mcap")
    _cut(next(p.glob("*.mcap")))
    return p, r"c: unreadable bag .*magic"


def bad_yaml(d, b):
    p = write_rosbag2(d / "e", b)
    (p / "metadata.yaml").write_text("{{{ not yaml")
    return p, r"e: unreadable bag .*YAML"


def not_a_bag(d, b):
    p = d / "x.bag"
    p.write_bytes(b"hello world, not a bag")
    return p, r"x.bag: not a ROS 1 bag \(bad magic\)"


@pytest.mark.parametrize("case", [ros1_truncated, db3_truncated, mcap_bag_truncated, bad_yaml, not_a_bag],
                         ids=lambda c: c.__name__)
def test_damaged_bag(tmp_path, case):
    path, msg = case(tmp_path, synthetic_play(n_frames=8, width=16, height=16))
    with pytest.raises(LogError, match=msg):
        ingest.run(ingest.IngestParams(), {"raw": RawLog(path, "0" * 64, "play")})


def test_unreadable_demo_metadata_in_a_bag_is_an_error(tmp_path):
    """A ROS 2 bag whose hand_demo custom_data is not JSON: an error naming metadata.yaml, not a
    demo silently ingested without its task."""
    from pipeline.logs.synthetic import synthetic_hand
    from pipeline.logs.encodings import write_rosbag2

    bag = write_rosbag2(tmp_path / "demo", synthetic_hand(seed=1, n_frames=6, width=16, height=16))
    meta = bag / "metadata.yaml"
    text = meta.read_text()
    assert "hand_demo" in text
    ok = ingest.run(ingest.IngestParams(), {"raw": RawLog(bag, "0" * 64, "hand")})
    assert ok.meta["task"]  # the writer's record is read
    lines = text.splitlines()
    i = next(k for k, ln in enumerate(lines) if ln.strip().startswith("hand_demo:"))
    lines[i] = lines[i].split("hand_demo:")[0] + "hand_demo: 'task=open'"
    meta.write_text("\n".join(lines) + "\n")
    with pytest.raises(LogError, match=r"metadata\.yaml: custom_data 'hand_demo' is not a JSON object"):
        ingest.run(ingest.IngestParams(), {"raw": RawLog(bag, "0" * 64, "hand")})
