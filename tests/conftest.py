"""Shared fixtures: tiny synthetic logs written by the public writers, and the `hand` CLI.

``hand(...)`` runs the CLI in-process (fast); ``hand_proc(...)`` runs it as a subprocess (for
kill -9 and concurrency tests). Both pass ``--store`` and keep progress bars and Rerun off
unless asked.
"""
from __future__ import annotations

import hashlib
import json
import os
import signal
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
SMALL = dict(n_frames=10, width=32, height=32)


def write_play(folder: Path, n: int, start: int = 0, **kw) -> list[Path]:
    from pipeline.logs.synthetic import synthetic_play
    from pipeline.logs.write import write_mcap

    return [write_mcap(folder / f"play_{i:03d}.mcap", synthetic_play(seed=i, **{**SMALL, **kw}))
            for i in range(start, start + n)]


def write_hand(folder: Path, n: int, start: int = 0, **kw) -> list[Path]:
    from pipeline.logs.synthetic import synthetic_hand
    from pipeline.logs.write import write_mcap

    return [write_mcap(folder / f"hand_{i:03d}.mcap", synthetic_hand(seed=i, **{**SMALL, **kw}))
            for i in range(start, start + n)]


class Hand:
    """The `hand` CLI on one store and one dataset (play + hand folders)."""

    def __init__(self, root: Path):
        self.root = root
        self.store = root / "store"
        self.play = root / "play"
        self.handdir = root / "hand"
        self.play.mkdir(parents=True, exist_ok=True)

    def argv(self, *args: str, viz: bool = False, dataset: bool = True) -> list[str]:
        cmd, rest = args[0], list(args[1:])
        out = ["--store", str(self.store), "--set", "run.progress=false", cmd] + rest
        if dataset and cmd in ("run", "status", "watch", "playset"):
            out += ["--play", str(self.play), "--hand", str(self.handdir)]
            if not viz and cmd != "status":  # status runs nothing, so it has no --no-viz
                out.append("--no-viz")
        return out

    def __call__(self, *args: str, viz: bool = False, jobs: int = 1) -> int:
        from pipeline.cli.main import main

        extra = ["-j", str(jobs)] if args[0] in ("run", "watch") else []
        return main(self.argv(*args, viz=viz) + extra)

    def proc(self, *args: str, viz: bool = False, jobs: int = 1, **kw) -> subprocess.Popen:
        """The CLI in a child process, with SIGINT at its default as from a terminal: a test run that a
        non-interactive shell started in the background (a CI script) has SIGINT ignored, and every
        child would inherit that and never see a test's Ctrl-C."""
        extra = ["-j", str(jobs)] if args[0] in ("run", "watch") else []
        env = {**os.environ, "PYTHONPATH": str(ROOT)}
        kw.setdefault("preexec_fn", lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
        return subprocess.Popen([sys.executable, "-m", "pipeline.cli.main", *self.argv(*args, viz=viz), *extra],
                                stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env, cwd=ROOT, **kw)

    def status_json(self, *targets: str) -> dict:
        r = subprocess.run([sys.executable, "-m", "pipeline.cli.main", *self.argv("status", "--json", *targets)],
                           capture_output=True, text=True, env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT)
        assert r.returncode == 0, r.stderr
        return json.loads(r.stdout)


@pytest.fixture(autouse=True)
def _built_in_config():
    """Tests run on the built-in defaults plus what they pass, not on the checkout's configs/demo.toml
    that a bare `hand` would find (pipeline/project.py ``find_config``); --config still wins. Its own
    MonkeyPatch, so a test's ``monkeypatch.undo()`` keeps it."""
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv("HAND_CONFIG", "none")
        yield


@pytest.fixture
def hand(tmp_path) -> Hand:
    return Hand(tmp_path)


def snapshot(store: Path) -> dict[str, str]:
    """relative path -> sha256 of every object and record in a local store."""
    out = {}
    for sub in ("objects", "records"):
        for p in sorted((store / sub).rglob("*")):
            if p.is_file():
                out[str(p.relative_to(store))] = hashlib.sha256(p.read_bytes()).hexdigest()
    return out


def records(store: Path) -> list[dict]:
    return [json.loads(p.read_bytes()) for p in sorted((store / "records").rglob("*")) if p.is_file()]
