"""The local content-addressed store: keys, immutability, idempotence, verify and gc."""
from __future__ import annotations

import hashlib
import os
import stat

import pytest

from pipeline.errors import StoreError
from pipeline.runner import run_key
from stores import open_store
from stores.local import LocalStore

PINNED = "c815b52b3afee1d0a422a07f2f8270a5bbbe8f6e7d5fad607c542f3b07f42685"


def test_run_key_is_pinned():
    """Changing how keys are computed invalidates every store; this literal must not move."""
    key = run_key("ingest", 1, {"width": 128, "height": 128}, {"raw": "ab" * 32})
    assert key == PINNED
    canon = '{"inputs":{"raw":"' + "ab" * 32 + '"},"params":{"height":128,"width":128},"stage":"ingest","version":1}'
    assert key == hashlib.sha256(canon.encode()).hexdigest()
    assert run_key("ingest", 2, {"width": 128, "height": 128}, {"raw": "ab" * 32}) != key  # version counts
    assert run_key("ingest", 1, {"width": 64, "height": 128}, {"raw": "ab" * 32}) != key  # params count


def test_objects_fan_out_read_only_and_idempotent(tmp_path):
    st = open_store(str(tmp_path / "s"))
    assert isinstance(st, LocalStore)
    oid = st.put(b"hello")
    assert oid == hashlib.sha256(b"hello").hexdigest()
    p = tmp_path / "s" / "objects" / oid[:2] / oid[2:]
    assert p.read_bytes() == b"hello"
    assert stat.S_IMODE(p.stat().st_mode) & 0o222 == 0  # read-only
    before = (p.stat().st_ino, p.stat().st_mtime_ns)
    assert st.put(b"hello") == oid  # putting it again does nothing
    assert (p.stat().st_ino, p.stat().st_mtime_ns) == before
    assert st.get(oid) == b"hello" and st.has(oid) and list(st.iter_objects()) == [oid]
    assert list((tmp_path / "s" / "tmp").iterdir()) == []
    with pytest.raises(StoreError, match="not in store"):
        st.get("0" * 64)
    with pytest.raises(StoreError, match="not a sha256 key"):
        st.get("../etc/passwd")


def test_records_are_immutable(tmp_path):
    st = LocalStore(tmp_path / "s")
    st.put_record(PINNED, {"objects": {"output": "x"}, "n": 1})
    st.put_record(PINNED, {"objects": {"output": "y"}, "n": 2})  # a record is never rewritten
    assert st.get_record(PINNED)["n"] == 1
    assert st.get_record("1" * 64) is None
    p = tmp_path / "s" / "records" / PINNED[:2] / PINNED[2:]
    assert stat.S_IMODE(p.stat().st_mode) & 0o222 == 0


def test_verify_and_gc_cli(hand, capsys):
    from tests.conftest import write_play

    write_play(hand.play, 2)
    assert hand("run", "ingest") == 0
    st = LocalStore(hand.store)
    kept = st.referenced()
    orphan = st.put(b"nobody references me")
    capsys.readouterr()
    assert hand("store", "verify") == 0
    assert "ok: 3 objects verified" in capsys.readouterr().out

    assert hand("store", "gc", "--dry-run") == 0  # too young: a running task may be about to use it
    assert "0 unreferenced object(s) found" in capsys.readouterr().out
    assert hand("store", "gc", "--dry-run", "--min-age", "0") == 0
    assert f"would remove {orphan}" in capsys.readouterr().out and st.has(orphan)
    (hand.store / "tmp" / "abc.killed-writer").write_bytes(b"half")  # what a kill -9 may leave
    assert hand("store", "gc") == 0 and (hand.store / "tmp" / "abc.killed-writer").exists()  # may be live
    assert hand("store", "gc", "--min-age", "0") == 0
    assert list((hand.store / "tmp").iterdir()) == []
    assert f"removed {orphan}" in capsys.readouterr().out
    assert not st.has(orphan) and all(st.has(o) for o in kept)

    victim = sorted(kept)[0]
    p = hand.store / "objects" / victim[:2] / victim[2:]
    os.chmod(p, 0o644)
    p.write_bytes(p.read_bytes()[:-1] + b"!")  # bit rot
    assert hand("store", "verify") == 1
    err = capsys.readouterr().err
    assert f"CORRUPT {victim}" in err and "1 of 2 objects are corrupt" in err
