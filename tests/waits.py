"""Event-based waits for tests: poll a condition, with a limit far above any normal run.

The limit only turns a hang into a failure with a message; it is not a speed claim (speed is
measured in bench/ and experiments/). Keep it well above what a loaded 2-core machine needs.
"""
from __future__ import annotations

import time
from typing import Callable, TypeVar

T = TypeVar("T")
GENEROUS_S = 300.0


def wait_for(cond: Callable[[], T], what: str, limit_s: float = GENEROUS_S, poll_s: float = 0.02) -> T:
    """Return ``cond()``'s first truthy value; AssertionError naming ``what`` after ``limit_s``."""
    end = time.monotonic() + limit_s
    while True:
        v = cond()
        if v:
            return v
        if time.monotonic() > end:
            raise AssertionError(f"gave up after {limit_s:.0f} s waiting for {what}")
        time.sleep(poll_s)
