"""What the CLI prints: --version, a description in every --help, no flags that do nothing, a quiet
exit into a closed pipe, progress bars only on a terminal, and the simulated-data table."""
from __future__ import annotations

import io
import os
import subprocess
import sys

import pytest

from tests.conftest import ROOT, write_play


def _cli(*args: str, **kw) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "pipeline.cli.main", *args], capture_output=True, text=True,
                          env={**os.environ, "PYTHONPATH": str(ROOT)}, cwd=ROOT, **kw)


def test_version():
    from importlib.metadata import version

    r = _cli("--version")
    assert r.returncode == 0 and r.stdout.strip() == f"hand {version('hand-pipeline')}"


def _subparsers(p, prefix=()):
    import argparse

    for action in p._actions:
        if isinstance(action, argparse._SubParsersAction):
            for name, sp in action.choices.items():
                yield prefix + (name,), sp
                yield from _subparsers(sp, prefix + (name,))


def test_every_command_has_a_description():
    from pipeline.cli.main import parser

    cmds = dict(_subparsers(parser()))
    assert {("status",), ("show",), ("watch",), ("view",), ("store", "gc"), ("sim", "data")} <= set(cmds)
    missing = [" ".join(k) for k, sp in cmds.items() if not (sp.description or "").strip()]
    assert not missing, f"commands without a --help description: {missing}"
    help_text = _cli("status", "--help").stdout
    assert "stale" in help_text and "--executor" not in help_text and "--no-viz" not in help_text


@pytest.mark.parametrize("flag", ["--executor=dask", "--no-viz", "-j2", "--scheduler=local"])
def test_status_rejects_run_flags(flag, capsys):
    from pipeline.cli.main import parser

    with pytest.raises(SystemExit) as e:
        parser().parse_args(["status", flag])
    assert e.value.code == 2 and "unrecognized arguments" in capsys.readouterr().err
    parser().parse_args(["run", flag])  # commands that run stages keep them


def test_status_json_into_a_closed_pipe_exits_quietly(hand):
    write_play(hand.play, 2)
    assert hand("run", "ingest") == 0
    read, write = os.pipe()
    os.close(read)  # the reader is gone before the first byte, like `| head` after its lines
    try:
        r = subprocess.run([sys.executable, "-m", "pipeline.cli.main", *hand.argv("status", "--json")],
                           stdout=write, stderr=subprocess.PIPE, text=True, cwd=ROOT,
                           env={**os.environ, "PYTHONPATH": str(ROOT)})
    finally:
        os.close(write)
    assert r.returncode == 141, r.stderr
    assert "Traceback" not in r.stderr and "BrokenPipeError" not in r.stderr, r.stderr


class _Terminal(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_bars_only_on_a_terminal(monkeypatch):
    from pipeline.cli import output
    from pipeline.project import load_project
    from pipeline.runner import step_bars

    cfg, quiet = load_project(None), load_project(None, ["run.progress=false"])
    assert output.job_bar("simulating logs", "log") is None  # pytest's stderr is not a terminal
    assert not step_bars(cfg)  # so no training step bars either
    term = _Terminal()
    monkeypatch.setattr(sys, "stderr", term)
    tick = output.job_bar("simulating logs", "log")
    for done in range(1, 4):
        tick(done, 3)
    assert "simulating logs" in term.getvalue() and "3/3" in term.getvalue()
    assert output.job_bar("simulating logs", "log", enabled=False) is None  # [run] progress = false
    assert step_bars(cfg) and not step_bars(quiet)
    assert "HAND_PROGRESS" not in os.environ  # a setting of the run, not an environment variable


def test_pool_workers_drop_step_bars(monkeypatch):
    """A task the runner runs inline on a terminal draws its training step bar; one sent to a pool
    worker (or a Dask worker) does not. Nothing travels through the environment."""
    from pipeline.executors import _set_env, for_worker
    from pipeline.task import TaskSpec

    spec = TaskSpec(key="0" * 64, node="pretrain", stage="pretrain", module="", params={}, inputs={}, input_ids={},
                    log=None, label="dataset", progress=True)
    assert not for_worker(spec).progress and for_worker(spec).key == spec.key
    assert for_worker(for_worker(spec)) == for_worker(spec)
    _set_env({**os.environ, "HAND_TEST_MARK": "kept"})  # what a pool worker runs first: the run's environment
    assert os.environ["HAND_TEST_MARK"] == "kept"
    monkeypatch.delenv("HAND_TEST_MARK")


def test_demo_prints_a_table_and_writes_the_json(tmp_path, capsys):
    import json

    from pipeline.cli.demo import generate
    from pipeline.project import load_project
    from tests.sim.test_dataset import TINY

    sim = {**TINY, "probe_tasks": []}
    cfg = load_project(None, [f"dataset.play=['{tmp_path / 'play'}']", f"dataset.demo=['{tmp_path / 'hand'}']",
                              "dataset.probe=[]"], sim=sim)
    generate(cfg, 1, tmp_path / "reports")
    out = capsys.readouterr().out
    assert "role" in out and "play" in out and "{" not in out and max(map(len, out.splitlines())) < 160
    saved = json.loads((tmp_path / "reports" / "sim_data.json").read_text())
    assert saved["play"]["generated"] == 2 and saved["config"]["episodes"] == 2
    generate(cfg, 1, tmp_path / "reports", as_json=True)  # nothing new to simulate; the JSON on stdout
    again = json.loads(capsys.readouterr().out)
    assert again["play"]["logs"] == 2 and again["play"]["generated"] == 0
