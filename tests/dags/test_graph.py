"""The graph is consistent: every node's stage is registered, inputs name earlier nodes, and
node param overrides are valid params of their stage."""
from __future__ import annotations

import sys

from dags.graph import GRAPH, closure, load_stage, nodes
from pipeline.config import build


def test_every_node_loads_and_overrides_are_valid():
    names = nodes()
    assert len(names) == len(GRAPH)
    for node in GRAPH:
        stage = load_stage(node)
        assert stage.name == node.stage
        build(stage.params, node.params, node.name)  # raises on an unknown override key


def test_closure_is_topological_and_includes_ancestors():
    order = [n.name for n in closure(["paths"])]
    assert order == ["ingest", "point", "track", "segment", "paths"]
    assert {"index", "pretrain", "retrieve.hand"} <= {n.name for n in closure(["finetune.hand"])}


def test_stage_modules_do_not_import_torch_at_import_time():
    """`make` with nothing to do must stay fast: torch is imported inside run() only."""
    import subprocess

    code = ("import sys\nfrom dags.graph import GRAPH, load_stage\n[load_stage(n) for n in GRAPH]\n"
            "heavy=[m for m in ('torch','mujoco','transformers','dask','dagster','rerun') if m in sys.modules]\n"
            "print(','.join(heavy))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"stage modules import heavy packages at import time: {out.stdout}"
