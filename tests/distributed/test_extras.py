"""Without the optional extras, the s3 store and the dask executor say which extra to install."""
from __future__ import annotations

import sys

import pytest

from pipeline.errors import MissingExtraError


def test_s3_without_boto3(monkeypatch):
    import stores.s3

    monkeypatch.setitem(sys.modules, "boto3", None)
    monkeypatch.setattr(stores.s3, "_CLIENTS", {})
    monkeypatch.setattr(stores.s3, "_STORES", {})
    from stores import open_store

    with pytest.raises(MissingExtraError, match=r"boto3.*\.\[s3\]"):
        open_store("s3://hand-bucket/prefix")


def test_dask_without_distributed(monkeypatch):
    from pipeline.executors import make_executor

    monkeypatch.setitem(sys.modules, "distributed", None)
    with pytest.raises(MissingExtraError, match=r"distributed.*\.\[dask\]"):
        make_executor("dask", jobs=2, scheduler="local").client  # noqa: B018


def test_stale_lease_is_taken_over_and_cleaned(s3_url, monkeypatch):
    import json

    import stores.s3
    from stores import open_store

    st = open_store(s3_url)
    key = "cd" * 32
    dead = {"host": "another-machine", "pid": 1, "t": 0.0}  # a holder that died long ago
    st._put(st._k("locks", key), json.dumps(dead).encode(), False)
    with st.lock(key):  # does not wait for the dead holder
        pass
    st._put(st._k("locks", key), json.dumps(dead).encode(), False)
    monkeypatch.setattr(stores.s3, "LOCK_STALE_S", -1.0)  # every lease counts as stale now
    assert st.clean_tmp() == 1
