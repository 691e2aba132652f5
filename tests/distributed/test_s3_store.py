"""The s3:// store against a real S3-compatible server (moto) on loopback, not a stubbed client."""
from __future__ import annotations

import boto3
import pytest

from pipeline import toy_stages
from pipeline.errors import StoreError
from pipeline.executors import LocalExecutor
from pipeline.runner import run
from stores import open_store
from stores.base import sha256_hex
from stores.s3 import S3Store
from tests.distributed.conftest import outputs, toy_cfg, write_logs

KEY = "ab" * 32  # a run key


def _raw(store: S3Store):
    return boto3.client("s3", endpoint_url=store.endpoint), store.bucket


def test_round_trip_and_layout(s3_url):
    st = open_store(s3_url)
    assert isinstance(st, S3Store) and st.url == s3_url
    oid = st.put(b"hello")
    assert oid == sha256_hex(b"hello") and st.put(b"hello") == oid  # idempotent
    assert st.get(oid) == b"hello" and st.has(oid) and not st.has("0" * 64)
    assert list(st.iter_objects()) == [oid]
    c, bucket = _raw(st)
    c.head_object(Bucket=bucket, Key=f"stores/lab/objects/{oid[:2]}/{oid[2:]}")  # the documented layout
    with pytest.raises(StoreError, match="not in store"):
        st.get("0" * 64)
    assert st.get_record(KEY) is None
    st.put_record(KEY, {"objects": {"output": oid}, "n": 1})
    assert st.get_record(KEY)["n"] == 1 and [k for k, _ in st.iter_records()] == [KEY]
    st.put_failure(KEY, {"error": "boom"})
    assert st.get_failure(KEY)["error"] == "boom"
    st.clear_failure(KEY)
    assert st.get_failure(KEY) is None
    st.set_ref("track/abc", KEY)
    assert st.get_ref("track/abc") == KEY and st.get_ref("track/none") is None
    with st.lock(KEY):
        assert c.list_objects_v2(Bucket=bucket, Prefix="stores/lab/locks/")["KeyCount"] == 1
    assert c.list_objects_v2(Bucket=bucket, Prefix="stores/lab/locks/")["KeyCount"] == 0


def test_records_only_after_objects_and_never_rewritten(s3_url):
    st = open_store(s3_url)
    with pytest.raises(StoreError, match="objects not in the store"):
        st.put_record(KEY, {"objects": {"output": sha256_hex(b"never put")}})
    assert st.get_record(KEY) is None
    oid, other = st.put(b"a"), st.put(b"b")
    st.put_record(KEY, {"objects": {"output": oid}})
    st.put_record(KEY, {"objects": {"output": other}})  # a racing duplicate: the first record wins
    assert st.get_record(KEY)["objects"]["output"] == oid


def test_failed_put_leaves_nothing_visible(s3_url):
    """An upload cut off before the server answers leaves no object, whole or partial."""
    st = open_store(s3_url)

    def cut(request, **_):
        raise ConnectionResetError("network cut mid-upload")

    st.c.meta.events.register_first("before-send.s3.PutObject", cut)
    try:
        with pytest.raises(Exception):
            st.put(b"x" * 100_000)
    finally:
        st.c.meta.events.unregister("before-send.s3.PutObject", cut)
    assert not st.has(sha256_hex(b"x" * 100_000)) and list(st.iter_objects()) == []


def test_verify_and_gc(s3_url, capsys):
    from pipeline.cli.main import main

    st = open_store(s3_url)
    keep, dead, bad = st.put(b"keep"), st.put(b"dead"), st.put(b"bad")
    st.put_record(KEY, {"objects": {"output": keep, "recording": bad}})
    assert st.verify() == []
    c, bucket = _raw(st)
    # corrupt it behind the store's back
    c.put_object(Bucket=bucket, Key=f"stores/lab/objects/{bad[:2]}/{bad[2:]}", Body=b"bit rot")
    assert st.verify() == [bad]
    with pytest.raises(StoreError, match="corrupt"):
        st.get(bad)
    fast = open_store(s3_url + "&verify=0")  # reads trust the bytes; verify still re-hashes
    assert fast.get(bad) == b"bit rot" and fast.verify() == [bad]
    assert main(["--store", s3_url, "store", "verify"]) == 1
    assert f"CORRUPT {bad}" in capsys.readouterr().err
    assert main(["--store", s3_url, "store", "gc", "--dry-run", "--min-age", "0"]) == 0 and st.has(dead)
    assert 0 <= st.object_age_s(dead) < 60
    assert main(["--store", s3_url, "store", "gc"]) == 0 and st.has(dead)  # young: maybe a task in flight
    assert main(["--store", s3_url, "store", "gc", "--min-age", "0"]) == 0
    assert sorted(st.iter_objects()) == sorted([keep, bad])


def test_bad_url_and_missing_bucket(s3_server):
    with pytest.raises(StoreError, match="unknown"):
        open_store(f"s3://hand-x/p?endpoint_url={s3_server}&colour=red")
    with pytest.raises(StoreError, match="create the bucket"):
        open_store(f"s3://hand-no-such-bucket/p?endpoint_url={s3_server}")
    with pytest.raises(StoreError, match="profile"):
        open_store(f"s3://hand-x/p?endpoint_url={s3_server}&profile=no-such-profile")


def test_runner_on_s3_store(s3_url, tmp_path, monkeypatch):
    """The runner with the S3 store: same outputs as on the local store; a second run runs nothing."""
    counter = tmp_path / "counter.txt"
    monkeypatch.setenv("HAND_TOY_COUNTER", str(counter))
    write_logs(tmp_path / "play", 3)
    cfg = toy_cfg(tmp_path / "play")
    ex = LocalExecutor(jobs=1)
    s3 = run(open_store(s3_url), cfg, [], executor=ex, echo=lambda m: None, graph=toy_stages.GRAPH)
    local = run(open_store(str(tmp_path / "store")), cfg, [], executor=ex, echo=lambda m: None, graph=toy_stages.GRAPH)
    assert outputs(s3) == outputs(local) and all(outputs(s3).values())
    n = len(counter.read_text().splitlines())
    again = run(open_store(s3_url), cfg, [], executor=ex, echo=lambda m: None, graph=toy_stages.GRAPH)
    assert len(counter.read_text().splitlines()) == n  # everything cached
    assert {o.state for outs in again.out.values() for o in outs.values()} == {"done"}
    assert open_store(s3_url).verify() == []
