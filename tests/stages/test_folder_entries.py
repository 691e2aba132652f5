"""Bad folder entries: a symlink loop, a dangling link, something unreadable, or a bag folder that
cannot be opened is a failed log with a one-line error naming it; the other logs complete, `hand run`
exits 1 and `hand status` shows it failed. Nothing is skipped without a word."""
from __future__ import annotations

import json
import os
from pathlib import Path

import pytest

from pipeline.logs.synthetic import synthetic_play
from pipeline.logs.encodings import write_rosbag2
from tests.conftest import SMALL, write_play


def symlink_loop(d: Path) -> Path:
    os.symlink(d / "b.mcap", d / "a.mcap")
    os.symlink(d / "a.mcap", d / "b.mcap")
    return d / "a.mcap"


def dangling(d: Path) -> Path:
    os.symlink(d / "gone.mcap", d / "bad.mcap")
    return d / "bad.mcap"


def fifo(d: Path) -> Path:
    os.mkfifo(d / "bad.mcap")  # opening it would block forever
    return d / "bad.mcap"


def folder_named_mcap(d: Path) -> Path:
    (d / "bad.mcap").mkdir()
    return d / "bad.mcap"


def bag_without_metadata(d: Path) -> Path:
    bag = write_rosbag2(d / "rosbag", synthetic_play(seed=3, **SMALL))
    (Path(bag) / "metadata.yaml").unlink()
    return Path(bag)


CASES = {
    symlink_loop: r"symlink loop.*Fix: delete or repoint the link",
    dangling: r"dangling symlink \(points at .*gone\.mcap.*Fix: restore the target",
    fifo: r"a FIFO, not a log file.*Fix: ",
    folder_named_mcap: r"a folder, not a log file.*no metadata\.yaml.*Fix: ",
    bag_without_metadata: r"looks like a ROS 2 bag folder \(has rosbag\.db3\) but has no metadata\.yaml.*Fix: ",
}


@pytest.mark.parametrize("case", list(CASES), ids=lambda c: c.__name__)
def test_bad_entry_is_a_failed_log_and_the_rest_complete(hand, capsys, case):
    import re

    write_play(hand.play, 2)
    sub = hand.play / "sub"
    sub.mkdir()
    bad = case(sub)
    capsys.readouterr()

    assert hand("run", "ingest") == 1
    out = capsys.readouterr()
    names = ["a.mcap", "b.mcap"] if case is symlink_loop else [bad.name]  # both links of a loop are bad
    n_bad = len(names)
    failed = [ln for ln in out.out.splitlines() if ln.startswith("FAILED ingest")]
    assert len(failed) == n_bad and any(str(bad) in ln for ln in failed), out.out
    assert all(re.search(CASES[case], ln) for ln in failed), out.out
    assert "Traceback" not in out.err and "failed; see `hand status`" in out.err
    assert "ran 2" in out.out  # both good logs were ingested

    assert hand("status", "--json", "ingest") == 0
    st = json.loads(capsys.readouterr().out)["ingest"]
    states = sorted((v["state"], k.split("@")[0]) for k, v in st.items())
    good = [("done", "play_000.mcap"), ("done", "play_001.mcap")]
    want = sorted(good + [("failed", n) for n in names])
    assert states == want
    assert all(str(sub) in v["error"] for v in st.values() if v["state"] == "failed")

    assert hand("status", "ingest") == 0  # the human view lists the failure with its error
    text = capsys.readouterr().out
    assert re.search(r"failed\s+" + re.escape(bad.name) + r"@\w+: " + re.escape(str(bad)), text), text


def test_unreadable_file_is_a_failed_log(hand, capsys, monkeypatch):
    """No permission to read (simulated: tests run as root, which chmod 000 does not stop)."""
    import pipeline.rawlogs as rawlogs

    write_play(hand.play, 1)
    (bad,) = write_play(hand.play, 1, start=5)
    monkeypatch.setattr(rawlogs.os, "access", lambda p, mode: Path(p) != bad)
    assert hand("run", "ingest") == 1
    out = capsys.readouterr().out
    assert f"FAILED ingest play_005.mcap@" in out and f"{bad}: permission denied. Fix: chmod a+r {bad}" in out


def test_error_while_hashing_is_a_failed_log(hand, capsys, monkeypatch):
    """An I/O error after the checks (the file vanished, a disk error) quarantines that log only."""
    import pipeline.rawlogs as rawlogs

    write_play(hand.play, 2)
    real = rawlogs._hash_file

    def flaky(p, h=None):
        if Path(p).name == "play_001.mcap":
            raise OSError(5, "Input/output error")
        return real(p, h)

    monkeypatch.setattr(rawlogs, "_hash_file", flaky)
    assert hand("run", "ingest") == 1
    out = capsys.readouterr().out
    assert "play_001.mcap: cannot read (Input/output error)" in out and "ran 1" in out


def test_symlinked_folder_is_followed_once(hand, capsys):
    """Logs in a symlinked sub-folder count (os.walk used to skip them); a folder-link loop ends."""
    other = hand.root / "elsewhere"
    other.mkdir()
    write_play(other, 1, start=3)
    write_play(hand.play, 1)
    os.symlink(other, hand.play / "linked")
    os.symlink(hand.play, other / "back")  # a loop of folder links
    assert hand("run", "ingest") == 0
    assert "ran 2" in capsys.readouterr().out


def test_hidden_and_foreign_names_are_ignored(hand, capsys):
    """A writer's temporary dot-file and files that are not logs are not entries, good or bad."""
    write_play(hand.play, 1)
    (hand.play / ".play_009.mcap.tmp").write_bytes(b"partial")
    (hand.play / "notes.txt").write_text("x")
    os.symlink(hand.play / "nowhere", hand.play / "README")  # dangling, but not named as a log
    assert hand("run", "ingest") == 0
    assert "ran 1" in capsys.readouterr().out


def test_mcap_bag_without_metadata_is_read_chunk_by_chunk(hand, capsys):
    """A ROS 2 bag with MCAP storage and no metadata.yaml is not left out: its chunk is an MCAP log."""
    write_play(hand.play, 1)
    bag = Path(write_rosbag2(hand.play / "rosbag", synthetic_play(seed=3, **SMALL), storage="mcap"))
    (bag / "metadata.yaml").unlink()
    assert hand("run", "ingest") == 0
    assert "ran 2" in capsys.readouterr().out
