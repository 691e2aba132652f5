"""`hand stages`: each stage's schema, version, params (defaults, units) and backends."""
from __future__ import annotations

import json

from dags.graph import GRAPH, load_stage
from pipeline.cli.main import main


def test_stages_lists_every_stage_with_schema_params_and_backends(capsys):
    assert main(["stages", "--json"]) == 0
    rows = {r["stage"]: r for r in json.loads(capsys.readouterr().out)}
    assert set(rows) == {load_stage(n).name for n in GRAPH}
    tr = rows["track"]
    assert (tr["schema"], tr["schema_version"]) == ("track", load_stage(GRAPH[3]).schema.version)
    assert tr["backends"] == ["lk", "cotracker3"]
    win = next(p for p in tr["params"] if p["name"] == "win_px")
    assert win == {"name": "win_px", "default": 9, "unit": "px", "doc": "LK window side, px (odd)", "backend": "lk",
                   "weights": False}
    ckpt = next(p for p in tr["params"] if p["name"] == "cotracker_ckpt")
    assert ckpt["backend"] == "cotracker3" and ckpt["weights"]
    assert rows["retrieve"]["nodes"] == ["retrieve.hand", "retrieve.no_vf", "retrieve.strap", "retrieve.random",
                                         "retrieve.oracle"]


def test_stages_text_and_unknown_name(capsys):
    assert main(["stages", "embed"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("embed v") and "-> embedding v" in out and "[dinov2] dinov2_dir = \"\"" in out
    assert main(["stages", "nope"]) == 2
    assert "unknown stage(s) nope" in capsys.readouterr().err
