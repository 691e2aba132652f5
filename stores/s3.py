"""S3-compatible object storage (AWS S3, MinIO, Ceph RGW...): one store shared by many machines.

URL: ``s3://BUCKET/PREFIX[?endpoint_url=http://HOST:9000&region=us-east-1&profile=lab&verify=0]``.
The endpoint may also come from ``AWS_ENDPOINT_URL``; credentials come from boto3's usual chain
(``AWS_ACCESS_KEY_ID``/``AWS_SECRET_ACCESS_KEY``, ``AWS_PROFILE``, an instance role), never the URL.

Keys under PREFIX follow stores/base.py (``objects/ab/cdef...`` etc.). The guarantees of the local
store hold here too:
- an object is one PUT, which S3 makes visible whole or not at all; it is sent with its SHA-256
  (``ChecksumSHA256``) so the server rejects a body damaged in transit, and ``If-None-Match: *`` so
  a stored object is never rewritten. Reads re-hash the bytes (``verify=0`` turns that off);
- ``put_record`` first checks that every object the record names exists (S3 is strongly
  read-after-write consistent), then writes it with ``If-None-Match: *``: the first record wins;
- ``lock`` is a best-effort, refreshed lease (see ``S3Store.lock``): correctness never depends on
  it, it only saves duplicate work when two runners race on one run key.
"""
from __future__ import annotations

import base64
import json
import os
import socket
import threading
import time
from contextlib import contextmanager
from typing import Any, Iterator
from urllib.parse import parse_qs, urlsplit

from pipeline.errors import MissingExtraError, StoreError
from stores.base import STORE_BACKENDS, Store, check_key, sha256_hex

LOCK_STALE_S = float(os.environ.get("HAND_S3_LOCK_STALE_S", "120"))  # a lease not refreshed for this long is dead
_CLIENTS: dict[tuple, Any] = {}  # (pid, endpoint, region, profile) -> boto3 client; clients are thread-safe


def _client(endpoint: str | None, region: str | None, profile: str | None):
    key = (os.getpid(), endpoint, region, profile)
    if key not in _CLIENTS:
        try:
            import boto3
            from botocore.config import Config
        except ImportError:
            raise MissingExtraError("boto3", "s3", "the s3:// store") from None
        try:
            session = boto3.session.Session(profile_name=profile, region_name=region or None)
        except Exception as e:  # noqa: BLE001 - e.g. botocore.exceptions.ProfileNotFound
            raise StoreError(f"s3 store: {e}. Fix: name a profile from ~/.aws/config in ?profile=") from None
        cfg = Config(retries={"max_attempts": 8, "mode": "standard"}, max_pool_connections=32)
        _CLIENTS[key] = session.client("s3", endpoint_url=endpoint or None, config=cfg)
    return _CLIENTS[key]


def _code(e: Exception) -> str:
    return str(getattr(e, "response", {}).get("Error", {}).get("Code", ""))


class S3Store(Store):
    def __init__(self, url: str):
        u = urlsplit(url)
        q = {k: v[-1] for k, v in parse_qs(u.query).items()}
        unknown = sorted(set(q) - {"endpoint_url", "region", "profile", "verify"})
        if not u.netloc or unknown:
            raise StoreError(f"bad store URL {url!r}: expected s3://BUCKET/PREFIX with optional "
                             f"?endpoint_url=&region=&profile=&verify=0 (unknown: {unknown})")
        self.bucket, self.prefix = u.netloc, u.path.strip("/")
        self.endpoint = q.get("endpoint_url") or os.environ.get("AWS_ENDPOINT_URL")
        self.verify_reads = q.get("verify", "1") not in ("0", "false")
        self.url = url
        self.c = _client(self.endpoint, q.get("region"), q.get("profile"))
        try:
            self.c.head_bucket(Bucket=self.bucket)
        except Exception as e:  # noqa: BLE001 - botocore raises several types here
            raise StoreError(f"cannot open bucket {self.bucket!r} at {self.endpoint or 'AWS'} ({e}). Fix: create "
                             f"the bucket, check credentials (AWS_ACCESS_KEY_ID...) and endpoint_url") from None

    def _k(self, *parts: str) -> str:
        return "/".join(p for p in (self.prefix, *parts) if p)

    def _fan(self, kind: str, key: str) -> str:
        return self._k(kind, key[:2], key[2:])

    def _put(self, key: str, data: bytes, create_only: bool, **extra: Any) -> bool:
        """One PUT. With ``create_only`` an existing key is left alone; returns False then."""
        try:
            self.c.put_object(Bucket=self.bucket, Key=key, Body=data, **({"IfNoneMatch": "*"} if create_only else {}),
                              **extra)
            return True
        except Exception as e:  # noqa: BLE001
            if create_only and _code(e) in ("PreconditionFailed", "412", "ConditionalRequestConflict"):
                return False
            raise StoreError(f"s3://{self.bucket}/{key}: PUT failed ({e}). Fix: check the endpoint and "
                             f"credentials, then re-run (nothing partial was written)") from None

    def _read(self, key: str) -> bytes | None:
        try:
            return self.c.get_object(Bucket=self.bucket, Key=key)["Body"].read()
        except Exception as e:  # noqa: BLE001
            if _code(e) in ("NoSuchKey", "404", "NotFound"):
                return None
            raise StoreError(f"s3://{self.bucket}/{key}: GET failed ({e})") from None

    def _list(self, kind: str) -> Iterator[str]:
        """Keys (without PREFIX/kind/) under one kind, in S3 (lexicographic) order."""
        base = self._k(kind) + "/"
        for page in self.c.get_paginator("list_objects_v2").paginate(Bucket=self.bucket, Prefix=base):
            for item in page.get("Contents", []):
                yield item["Key"][len(base):]

    def _delete(self, key: str) -> None:
        self.c.delete_object(Bucket=self.bucket, Key=key)  # deleting a missing key is not an error in S3

    # -- objects ---------------------------------------------------------------------------
    def put(self, data: bytes) -> str:
        oid = sha256_hex(data)
        if not self.has(oid):
            digest = base64.b64encode(bytes.fromhex(oid)).decode()
            self._put(self._fan("objects", oid), data, True, ChecksumSHA256=digest)
        return oid

    def get(self, oid: str) -> bytes:
        data = self._read(self._fan("objects", check_key(oid)))
        if data is None:
            raise StoreError(f"object {oid} not in store {self.url}. Fix: re-run `hand run`")
        if self.verify_reads and sha256_hex(data) != oid:
            raise StoreError(f"object {oid} in {self.url} is corrupt (its bytes hash differently). "
                             f"Fix: `hand store verify`, delete the records naming it, re-run")
        return data

    def has(self, oid: str) -> bool:
        try:
            self.c.head_object(Bucket=self.bucket, Key=self._fan("objects", check_key(oid)))
            return True
        except Exception as e:  # noqa: BLE001
            if _code(e) in ("404", "NoSuchKey", "NotFound"):
                return False
            raise StoreError(f"{self.url}: HEAD {oid} failed ({e})") from None

    def object_age_s(self, oid: str) -> float | None:
        """Seconds since the object was written (its LastModified), for `hand store gc --min-age`."""
        try:
            head = self.c.head_object(Bucket=self.bucket, Key=self._fan("objects", check_key(oid)))
        except Exception:  # noqa: BLE001 - gone or unreadable: no age to protect it
            return None
        return time.time() - head["LastModified"].timestamp()

    def iter_objects(self) -> Iterator[str]:
        for rest in self._list("objects"):
            yield rest.replace("/", "")

    def delete_object(self, oid: str) -> None:
        self._delete(self._fan("objects", check_key(oid)))

    # -- records ---------------------------------------------------------------------------
    def put_record(self, key: str, record: dict[str, Any]) -> None:
        missing = [o for o in (record.get("objects") or {}).values() if o and not self.has(o)]
        if missing:
            raise StoreError(f"record {key} names objects not in the store: {missing}. Fix: put the objects "
                             f"first (a record is written only after its objects)")
        self._put(self._fan("records", check_key(key)), json.dumps(record, sort_keys=True, indent=1).encode(), True)

    def get_record(self, key: str) -> dict[str, Any] | None:
        data = self._read(self._fan("records", key))
        return None if data is None else json.loads(data)

    def iter_records(self) -> Iterator[tuple[str, dict[str, Any]]]:
        for rest in self._list("records"):
            key = rest.replace("/", "")
            rec = self.get_record(key)
            if rec is not None:
                yield key, rec

    # -- failures / refs (mutable: plain PUTs, last writer wins) -----------------------------
    def put_failure(self, key: str, failure: dict[str, Any]) -> None:
        self._put(self._fan("failures", check_key(key)), json.dumps(failure, indent=1).encode(), False)

    def get_failure(self, key: str) -> dict[str, Any] | None:
        data = self._read(self._fan("failures", key))
        return None if data is None else json.loads(data)

    def clear_failure(self, key: str) -> None:
        self._delete(self._fan("failures", key))

    def _ref(self, name: str) -> str:
        if not name or name.startswith(".") or ".." in name.split("/"):
            raise StoreError(f"bad ref name {name!r}")
        return self._k("refs", name)

    def set_ref(self, name: str, value: str) -> None:
        if self.get_ref(name) != value:
            self._put(self._ref(name), value.encode(), False)

    def get_ref(self, name: str) -> str | None:
        data = self._read(self._ref(name))
        return None if data is None else data.decode()

    @contextmanager
    def lock(self, key: str, poll_s: float = 0.5) -> Iterator[None]:
        """Best-effort lease on a run key: ``locks/<key>`` created with ``If-None-Match: *``.

        The holder refreshes the lease every ``LOCK_STALE_S / 4``. A waiter polls until the lease is
        deleted, is older than ``LOCK_STALE_S`` (its holder died on some machine), or names a dead
        process on this host; then it takes over. Two holders at once (a race in the takeover, or a
        holder that was only partitioned away) merely duplicate work: both write the same
        content-addressed objects and the first record wins.
        """
        lk = self._k("locks", check_key(key))

        def lease() -> bytes:
            return json.dumps({"host": socket.gethostname(), "pid": os.getpid(), "t": time.time()}).encode()

        while not self._put(lk, lease(), True):
            raw = self._read(lk)
            if raw is None:
                continue  # released between our PUT and GET
            held = json.loads(raw)
            dead = held.get("host") == socket.gethostname() and not _alive(held.get("pid"))
            if dead or time.time() - float(held.get("t", 0)) > LOCK_STALE_S:
                self._put(lk, lease(), False)  # take over a dead holder's lease
                break
            time.sleep(poll_s)
        done = threading.Event()

        def refresh() -> None:
            while not done.wait(LOCK_STALE_S / 4):
                self._put(lk, lease(), False)

        beat = threading.Thread(target=refresh, name=f"lease-{key[:8]}", daemon=True)
        beat.start()
        try:
            yield
        finally:
            done.set()
            beat.join()
            self._delete(lk)


    def clean_tmp(self) -> int:
        """Remove leases left by killed holders (what `hand store gc` calls); return how many."""
        base, n = self._k("locks") + "/", 0
        for page in self.c.get_paginator("list_objects_v2").paginate(Bucket=self.bucket, Prefix=base):
            for item in page.get("Contents", []):
                if time.time() - item["LastModified"].timestamp() > LOCK_STALE_S:
                    self._delete(item["Key"])
                    n += 1
        return n


def _alive(pid: Any) -> bool:
    try:
        os.kill(int(pid), 0)
    except PermissionError:
        return True  # exists, owned by someone else
    except (OSError, TypeError, ValueError):
        return False
    return True


_STORES: dict[tuple[int, str], S3Store] = {}  # one per process and URL: a task opens the store each time


@STORE_BACKENDS.register("s3")
def _s3_factory(url: str) -> S3Store | None:
    if not url.startswith("s3://"):
        return None
    if (os.getpid(), url) not in _STORES:
        _STORES[(os.getpid(), url)] = S3Store(url)
    return _STORES[(os.getpid(), url)]
