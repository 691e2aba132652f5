"""`hand adapt` on a toy graph: the per-stage table, the adapter id, --out, and bad input."""
import functools

import pytest

import pipeline.runner as runner
from dags.nodes import In, Node
from pipeline.cli.main import main
from schemas.artefact import Artefact
from pipeline import toy_stages

M = toy_stages.M
GRAPH = (
    Node("ingest", "toy_read", M, "log", (In("raw", "raw"),)),
    Node("pretrain", "toy_sum", M, "dataset", (In("parts", "ingest", "play"),)),
    Node("finetune.hand", "toy_sum", M, "demo", (In("parts", "ingest", "play"),)),
)


@pytest.fixture
def toy(tmp_path, monkeypatch):
    monkeypatch.setattr(runner, "run", functools.partial(runner.run, graph=GRAPH))
    monkeypatch.setattr(runner, "graph_of", lambda cfg: GRAPH)  # the project's graph is the toy one
    play = tmp_path / "play"
    play.mkdir()
    for i in range(2):
        (play / f"p{i}.mcap").write_bytes(bytes([i + 1]) * 10)
    demo = tmp_path / "demo.mcap"
    demo.write_bytes(b"\x07" * 5)
    return tmp_path, play, demo


def test_adapt_prints_breakdown_and_adapter(toy, capsys):
    tmp, play, demo = toy
    argv = ["--store", str(tmp / "store"), "adapt", str(demo), "--play", str(play), "--no-viz", "-j", "1"]
    assert main(argv + ["--out", str(tmp / "a.safetensors")]) == 0
    out = capsys.readouterr().out
    assert "ingest" in out and "finetune.hand" in out and "total (wall)" in out
    assert "2 play logs: 2 ran" in out
    line = next(ln for ln in out.splitlines() if ln.startswith("adapter: "))
    oid = line.split()[1]
    art = Artefact.from_bytes((tmp / "a.safetensors").read_bytes())
    assert art.schema == "toy_total" and len(oid) == 64
    assert main(argv) == 0  # second run: everything cached, same adapter
    out2 = capsys.readouterr().out
    assert f"adapter: {oid}" in out2 and "2 play logs: 0 ran" in out2


def test_adapt_bad_input(toy, capsys):
    tmp, play, _ = toy
    assert main(["--store", str(tmp / "store"), "adapt", str(tmp / "nope.mcap"), "--play", str(play)]) == 2
    assert "not found" in capsys.readouterr().err
    assert main(["--store", str(tmp / "store"), "adapt", str(tmp / "demo.mcap"), "--method", "zzz"]) == 2


def test_adapt_threads_becomes_the_finetune_thread_count():
    import argparse

    from pipeline.cli.adapt import ALONE_THREADS, demo_overrides
    from pipeline.errors import ConfigError

    ns = lambda **kw: argparse.Namespace(**{"task": None, "subtasks": None, "threads": None, **kw})  # noqa: E731
    assert demo_overrides(ns()) == {"stages": {"finetune": {"threads": ALONE_THREADS}}}
    assert ALONE_THREADS == min(2, __import__("os").cpu_count() or 1)
    assert demo_overrides(ns(threads=2)) == {"stages": {"finetune": {"threads": 2}}}
    assert demo_overrides(ns(threads=2, task="cook")) == {"stages": {"ingest": {"task": "cook"}, "finetune": {"threads": 2}}}
    with pytest.raises(ConfigError, match="--threads must be >= 1"):
        demo_overrides(ns(threads=0))


def test_adapt_trains_one_adapter_even_under_a_multi_seed_config(tmp_path):
    import argparse
    from pathlib import Path

    from pipeline.cli.adapt import for_one_demo

    bench_toml = Path(__file__).resolve().parents[2] / "configs" / "benchmark_affordances.toml"  # [run] bases = 3
    demo = tmp_path / "d.mcap"
    demo.write_bytes(b"\x07")
    args = argparse.Namespace(demo=str(demo), method="hand", task=None, subtasks=None, threads=None,
                              config=str(bench_toml), sets=["run.policy_seeds=3"], play=None, hand=None, probe=None,
                              jobs=None, executor=None, scheduler=None, no_viz=True, store=str(tmp_path / "s"))
    _, cfg, _ = for_one_demo(args)
    assert cfg.run.policy_seeds == 1 and cfg.run.bases == 1 and cfg.dataset.demo == (str(demo),) and cfg.dataset.probe == ()
