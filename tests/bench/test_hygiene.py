"""bench/ and experiments/ scripts use the project's public API only: no imports from tests/, no private
names of pipeline modules, no machine paths (they run from any clone)."""
from __future__ import annotations

import ast
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
SCRIPTS = sorted([*ROOT.glob("bench/*.py"), *ROOT.glob("experiments/*.py")])
MACHINE_PATH = re.compile(r"(?<![\w.])/(?:work|root|home|tmp)/")


def problems(source: str) -> list[str]:
    """What in one script's ``source`` reaches past the public API, as readable lines."""
    tree = ast.parse(source)
    pipeline_names: set[str] = set()  # local names bound to project modules
    out = []
    for node in ast.walk(tree):
        if isinstance(node, ast.ImportFrom) and node.module:
            top = node.module.split(".")[0]
            if top == "tests":
                out.append(f"line {node.lineno}: imports from tests/ ({node.module})")
            for a in node.names:
                if a.name.startswith("_"):
                    out.append(f"line {node.lineno}: imports the private name {node.module}.{a.name}")
                if top in ("pipeline", "sim", "schemas", "stores", "viz", "dags"):
                    pipeline_names.add(a.asname or a.name)
        elif isinstance(node, ast.Import):
            for a in node.names:
                if a.name.split(".")[0] == "tests":
                    out.append(f"line {node.lineno}: imports tests/ ({a.name})")
                if a.name.split(".")[0] in ("pipeline", "sim", "schemas", "stores", "viz", "dags"):
                    pipeline_names.add(a.asname or a.name.split(".")[0])
    for node in ast.walk(tree):
        if (isinstance(node, ast.Attribute) and node.attr.startswith("_") and not node.attr.startswith("__")
                and isinstance(node.value, ast.Name) and node.value.id in pipeline_names):
            out.append(f"line {node.lineno}: uses the private name {node.value.id}.{node.attr}")
    for i, line in enumerate(source.splitlines(), 1):
        if MACHINE_PATH.search(line):
            out.append(f"line {i}: a machine path: {line.strip()[:80]}")
    return out


def test_the_checker_finds_each_kind():
    bad = ("from tests.policy import synth\nfrom pipeline.task import _load_inputs\n"
           "from pipeline.retrieval import index as IX\nIX._OPEN.clear()\nSTORE = '/work/bm2/.hand/store'\n")
    found = problems(bad)
    assert len(found) == 4 and all(k in " ".join(found) for k in ("tests/", "_load_inputs", "IX._OPEN", "machine path"))
    assert problems("from pipeline.retrieval import index as IX\nIX.forget_open()\nx = 'a/work/b'\n") == []


@pytest.mark.parametrize("script", SCRIPTS, ids=lambda p: f"{p.parent.name}/{p.name}")
def test_scripts_use_the_public_api(script: Path):
    found = problems(script.read_text())
    assert not found, f"{script.relative_to(ROOT)}:\n" + "\n".join(found)


@pytest.mark.parametrize("folder", ["bench", "experiments"])
def test_every_script_has_its_line_in_the_index(folder: str):
    index = (ROOT / folder / "README.md").read_text()
    missing = [p.name for p in sorted((ROOT / folder).glob("*.py")) if f"`{p.name}`" not in index]
    assert not missing, f"{folder}/README.md has no line for {missing}. Fix: add one (what it asks or measures)"


def test_bench_holds_only_benchmarks_their_outputs_and_index():
    stray = [p.name for p in (ROOT / "bench").iterdir()
             if p.name != "README.md" and not (p.name.startswith("bench_") and p.suffix in (".py", ".out"))
             and p.name != "__pycache__"]
    assert not stray, f"bench/ holds {stray}. Fix: move experiments and their outputs to experiments/"
