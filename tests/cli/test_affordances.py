"""The affordances world through the real CLI (configs/smoke_affordances.toml): simulated grouped-task
logs -> every per-log stage -> retrieval -> the retrieval report, which scores the grouped tasks by
their own ground-truth labels and lists their groups; then a blind evaluation rolls out in the
world the demos were recorded in."""
from __future__ import annotations

import json
from pathlib import Path

from pipeline.stages.report_retrieval import render
from sim.tasks import GROUPED_TASKS, GROUPS

CONFIG = Path(__file__).resolve().parents[2] / "configs" / "smoke_affordances.toml"


def _hand(*argv: str) -> int:
    from pipeline.cli.main import main

    return main(["--config", str(CONFIG), "--set", "run.progress=false", *argv])


def test_smoke_affordances_runs_to_the_retrieval_report(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)  # the config's data folders are relative: they land here
    store = str(tmp_path / "store")
    assert _hand("--store", store, "sim", "data") == 0
    assert len(list((tmp_path / "data/smoke_aff/hand").glob("hand_*.mcap"))) == len(GROUPED_TASKS)  # no cook
    assert _hand("--store", store, "run", "report_retrieval", "--no-viz", "-j", "2") == 0
    assert _hand("--store", store, "report", "retrieval", "--out", str(tmp_path / "reports")) == 0
    rep = json.loads((tmp_path / "reports" / "retrieval.json").read_text())
    for m in ("hand", "strap", "random", "oracle"):
        assert set(rep["precision"][m]) == set(GROUPED_TASKS), m
    assert rep["groups"] == {g: list(ts) for g, ts in GROUPS.items()}
    assert "hand_grouped_each_task" in rep["goals"]
    # relevant = the play window's own ground-truth label (tap windows for tap, not reach): the oracle,
    # which retrieves by those labels, finds every behaviour in this play
    assert all(rep["precision"]["oracle"][t] >= 1 for t in GROUPED_TASKS), rep["precision"]["oracle"]
    md = (tmp_path / "reports" / "retrieval.md").read_text()
    assert "Task groups" in md and all(t in md for t in GROUPED_TASKS)
    assert render(rep) == md  # `hand report retrieval --from` gives the same table
    # the blind baseline on a grouped task's demo_task: rolled out in the affordances world
    assert _hand("--store", store, "--set", "stages.evaluate.trials=1", "--set", "stages.evaluate.horizon=8",
                 "--set", "stages.evaluate.image_size=32", "--set", "stages.evaluate.record_trials=0",
                 "run", "evaluate.blind", "--no-viz") == 0
