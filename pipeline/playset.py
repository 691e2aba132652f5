"""The play-set snapshot: which play logs pretraining reads. Advancing it is the user's choice.

New play logs are ingested, tracked, indexed and retrieved from as soon as they land (``hand run``,
``make reprocess``), but the base policy is pretrained on a named snapshot of the play set, so
cron never re-pretrains (minutes) and re-evaluates everything behind the user's back. ``hand
playset advance`` moves the snapshot to every play log in the dataset; the next ``hand run``
re-pretrains and re-evaluates. The first run takes a snapshot of the play logs it finds.

The snapshot lives in the store as the ref ``playset/current`` (canonical JSON: name, sorted raw
log ids, time); every snapshot also stays under ``playset/<name>``.
"""
from __future__ import annotations

import json
import time
from typing import Any

from schemas.artefact import canonical_json

REF = "playset/current"


def current(store) -> dict[str, Any] | None:
    raw = store.get_ref(REF)
    return json.loads(raw) if raw else None


def advance(store, log_ids: list[str]) -> tuple[dict[str, Any], bool]:
    """Point the snapshot at ``log_ids``. Returns (snapshot, changed)."""
    ids = sorted(set(log_ids))
    old = current(store)
    if old is not None and old["log_ids"] == ids:
        return old, False
    n = (old or {}).get("number", 0) + 1
    snap = {"name": f"playset-{n}", "number": n, "log_ids": ids, "created_unix": round(time.time(), 3)}
    store.set_ref(f"playset/{snap['name']}", canonical_json(snap))
    store.set_ref(REF, canonical_json(snap))
    return snap, True
