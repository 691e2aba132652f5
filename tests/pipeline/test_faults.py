"""Faults: kill -9 of `hand run` at random moments, and two `hand run` processes on one store."""
from __future__ import annotations

import hashlib
import json
import os
import random
import re
import signal
import time

from tests.conftest import Hand, records, write_play
from tests.waits import GENEROUS_S, wait_for


def _outputs(store) -> dict[str, str]:
    return {r["log"]: r["objects"]["output"] for r in records(store)}


def _assert_consistent(store) -> None:
    """No partial object or record is visible: every object matches its hash, every record is
    whole JSON and names only objects that exist."""
    objs = store / "objects"
    for p in objs.rglob("*"):
        if p.is_file():
            assert hashlib.sha256(p.read_bytes()).hexdigest() == p.parent.name + p.name, f"partial object {p}"
    for p in (store / "records").rglob("*"):
        if p.is_file():
            rec = json.loads(p.read_bytes())
            for oid in rec["objects"].values():
                assert (objs / oid[:2] / oid[2:]).is_file(), f"record {p.name} names missing object {oid}"


def _kill_after(p, store, n_records: int, rng: random.Random) -> bool:
    """SIGKILL the run (and its workers) once ``n_records`` records exist, plus a random few ms,
    so the kill lands at a random point inside a later task. False if it had already finished."""
    wait_for(lambda: p.poll() is not None or len(records(store)) >= n_records, f"{n_records} records",
             poll_s=0.002)
    time.sleep(rng.uniform(0.0, 0.03))  # where inside the next task the kill lands; not a time limit
    if p.poll() is not None:
        return False
    os.killpg(p.pid, signal.SIGKILL)  # no clean-up at all
    p.wait(GENEROUS_S)
    return True


def test_kill_9_at_random_moments(tmp_path):
    n = 24
    ref = Hand(tmp_path / "ref")
    write_play(ref.play, n, n_frames=20)
    assert ref.proc("run", "ingest", viz=True, jobs=2).wait(GENEROUS_S) == 0
    want = _outputs(ref.store)
    assert len(want) == n

    rng = random.Random(7)
    kills, trial = 0, 0
    while kills < 4 and trial < 12:  # a kill that comes after the run finished does not count: try again
        target = 0 if trial == 0 else rng.randint(1, n - 2)
        trial += 1
        h = Hand(tmp_path / f"victim{trial}")
        h.play.rmdir()
        h.play.symlink_to(ref.play)
        p = h.proc("run", "ingest", viz=True, jobs=2, start_new_session=True)
        kills += _kill_after(p, h.store, target, rng)
        _assert_consistent(h.store)
        done = len(records(h.store))
        p = h.proc("run", "ingest", viz=True, jobs=2)
        out, err = p.communicate(timeout=GENEROUS_S)
        assert p.returncode == 0, err
        if done < n:  # the next run completes exactly the missing work...
            assert re.search(rf"ingest\s+ran {n - done}, cached {done}, failed 0", out), (done, out)
        assert _outputs(h.store) == want  # ...and ends where an uninterrupted run ends
        _assert_consistent(h.store)
    assert kills >= 4, (kills, trial)


def test_two_runners_share_the_work(tmp_path):
    h = Hand(tmp_path)
    write_play(h.play, 24)
    procs = [h.proc("run", "ingest", jobs=1) for _ in range(2)]
    outs = [p.communicate(timeout=GENEROUS_S) for p in procs]
    assert [p.returncode for p in procs] == [0, 0], outs
    ran = [int(re.search(r"ingest\s+ran (\d+)", o).group(1)) for o, _ in outs]
    assert sum(ran) == 24  # every task ran exactly once across both processes
    assert len(records(h.store)) == 24
    _assert_consistent(h.store)
    assert {v["state"] for v in h.status_json("ingest")["ingest"].values()} == {"done"}
