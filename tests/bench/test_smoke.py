"""Every `make bench` script still runs: bench/bench_*.py --smoke, each in a subprocess.

A benchmark that nothing runs rots unseen (one crashed `make bench` for sessions), so each script
takes ``--smoke`` (tiny sizes, the same code paths) and must exit 0 and print at least one ratio
against its baseline, written as a number followed by ``x`` (``2.20x``). New scripts are picked up
by the glob; keep each one's smoke run to a few seconds.
"""
from __future__ import annotations

import os
import re
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted((ROOT / "bench").glob("bench_*.py"))
RATIO = re.compile(r"\d(?:\.\d+)?x\b")  # "2.20x", "380x"
LIMIT_S = 240  # turns a hang into a failure; far above a smoke run on a loaded 2-core machine
# End to end through the CLI (sim data, four `hand` runs with training and evaluation): not seconds.
SLOW = {"bench_reprocess": 540}  # under pytest-timeout's 600 s


def test_there_are_bench_scripts():
    assert len(SCRIPTS) >= 10, [p.name for p in SCRIPTS]


@pytest.mark.parametrize("script", [pytest.param(p, marks=[pytest.mark.slow] if p.stem in SLOW else [])
                                    for p in SCRIPTS], ids=[p.stem for p in SCRIPTS])
def test_bench_script_smoke(script: Path):
    env = {**os.environ, "MUJOCO_GL": "egl", "PYOPENGL_PLATFORM": "egl", "PYTHONPATH": str(ROOT)}
    r = subprocess.run([sys.executable, str(script), "--smoke"], cwd=ROOT, env=env, capture_output=True, text=True,
                       timeout=SLOW.get(script.stem, LIMIT_S))
    out = r.stdout + r.stderr
    assert r.returncode == 0, f"{script.name} --smoke exited {r.returncode}:\n{out[-4000:]}"
    assert any(RATIO.search(line) for line in r.stdout.splitlines()), \
        f"{script.name} --smoke printed no ratio (a number followed by x):\n{r.stdout[-2000:]}"
