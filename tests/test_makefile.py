"""The Makefile's recipes, read with ``make -n`` (nothing runs)."""
from __future__ import annotations

import re
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]


def _dry_run(target: str) -> str:
    """What `make -n TARGET STORE=/tmp/s` would run."""
    return subprocess.run(["make", "-n", target, "STORE=/tmp/s"], cwd=ROOT, capture_output=True, text=True,
                          check=True).stdout


@pytest.mark.skipif(shutil.which("make") is None, reason="no make on this machine")
def test_benchmark_gives_each_world_its_own_store():
    """A store pretrains on one play set (its snapshot): with one store, `make benchmark`'s affordances
    half found the kitchen's snapshot and could not pretrain from an empty store."""
    out = _dry_run("benchmark")
    stores = {cfg: set(re.findall(r"--store (\S+) --config " + re.escape(cfg), out))
              for cfg in ("configs/benchmark.toml", "configs/benchmark_affordances.toml")}
    assert stores["configs/benchmark.toml"] == {"/tmp/s"}, out
    assert len(stores["configs/benchmark_affordances.toml"]) == 1, out
    assert stores["configs/benchmark_affordances.toml"] != stores["configs/benchmark.toml"], out


@pytest.mark.skipif(shutil.which("make") is None, reason="no make on this machine")
def test_clean_store_deletes_both_benchmark_stores():
    """`make clean-store` left the affordances half's store behind (and its disk)."""
    out = _dry_run("clean-store")
    assert re.search(r"^rm -rf /tmp/s /tmp/s-affordances$", out, re.M), out
