"""Layers import downwards: no import cycle, no library importing a stage (or the exporters, the CLI,
the graph), rerun only in viz/.

The import graph is read statically (``ast``), every ``import`` counted wherever it sits: at module
level, inside a function (a lazy import still ties the two modules together; the index <-> touch
cycle was one), relative or absolute.
"""
from __future__ import annotations

import ast
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]
PACKAGES = ("pipeline", "dags", "viz", "stores", "schemas", "sim")
LIBRARIES = ("retrieval", "policy", "embedding", "tracking", "logs")  # under pipeline/: never import a stage
UPPER = ("pipeline.stages", "pipeline.export", "pipeline.cli", "dags")  # what the libraries sit below

# Cycles that are known and accepted, as sorted tuples of module names. Keep it empty.
ALLOWED_CYCLES: set[tuple[str, ...]] = set()


def module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(root: Path, packages: tuple[str, ...]) -> dict[str, dict[str, int]]:
    """{module: {imported module: line}} over every .py under ``root/<package>``; an import names the
    deepest module it reaches (``from a import b`` is a.b where a/b.py exists, else a). Imports of
    modules outside ``packages`` (numpy, rerun, ...) are kept under their full dotted name."""
    files = {module_name(p, root): p for pkg in packages for p in sorted((root / pkg).rglob("*.py"))}
    graph: dict[str, dict[str, int]] = {}
    for mod, path in files.items():
        is_pkg = path.name == "__init__.py"
        out: dict[str, int] = {}
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                targets = [a.name for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = node.module or ""
                if node.level:  # relative: from the module's package, up level - 1
                    pkg = mod.split(".") if is_pkg else mod.split(".")[:-1]
                    pkg = pkg[:len(pkg) - (node.level - 1)]
                    base = ".".join(pkg + ([base] if base else []))
                targets = [f"{base}.{a.name}" if f"{base}.{a.name}" in files else base for a in node.names]
            else:
                continue
            for t in targets:
                while t not in files and "." in t and t.split(".")[0] in packages:
                    t = t.rsplit(".", 1)[0]  # `import a.b.C`-like spellings: the module they reach
                if t != mod:
                    out.setdefault(t, node.lineno)
        graph[mod] = out
    return graph


def find_cycles(graph: dict[str, dict[str, int]]) -> list[list[str]]:
    """Each strongly connected component of more than one module, as one cycle path through it
    (``a -> b -> a``), found by Tarjan's algorithm (iterative)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on: set[str] = set()
    comps: list[list[str]] = []
    for start in graph:
        if start in index:
            continue
        work = [(start, iter(graph.get(start, {})))]
        index[start] = low[start] = len(index)
        stack.append(start)
        on.add(start)
        while work:
            v, it = work[-1]
            w = next((w for w in it if w in graph), None)
            if w is not None:
                if w not in index:
                    index[w] = low[w] = len(index)
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(graph.get(w, {}))))
                elif w in on:
                    low[v] = min(low[v], index[w])
                continue
            work.pop()
            if work:
                low[work[-1][0]] = min(low[work[-1][0]], low[v])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    comps.append(sorted(comp))
    return [_path(graph, set(c)) for c in comps]


def _path(graph: dict[str, dict[str, int]], comp: set[str]) -> list[str]:
    """A cycle through the component's first module: breadth-first back to it, inside the component."""
    start = min(comp)
    prev: dict[str, str] = {}
    frontier = [start]
    while frontier:
        nxt = []
        for v in frontier:
            for w in graph[v]:
                if w == start:
                    path = [v]
                    while path[-1] != start:
                        path.append(prev[path[-1]])
                    return [start] + path[::-1][1:] + [start] if len(path) > 1 else [start, v, start]
                if w in comp and w not in prev:
                    prev[w] = v
                    nxt.append(w)
        frontier = nxt
    return sorted(comp)


def layer_violations(graph: dict[str, dict[str, int]], libraries: tuple[str, ...] = LIBRARIES,
                     upper: tuple[str, ...] = UPPER, viz_only: str = "rerun") -> list[str]:
    """'module:line imports X' for every import from a library into an upper layer (a stage, the
    exporters, the CLI, the graph) and every import of ``viz_only`` outside viz/."""
    bad = []
    for mod, imports in sorted(graph.items()):
        lib = any(mod == f"pipeline.{p}" or mod.startswith(f"pipeline.{p}.") for p in libraries)
        for t, line in sorted(imports.items()):
            if lib and any(t == u or t.startswith(u + ".") for u in upper):
                bad.append(f"{mod}:{line} imports {t} (a library imports an upper layer; move the helper down)")
            if (t == viz_only or t.startswith(viz_only + ".")) and not (mod == "viz" or mod.startswith("viz.")):
                bad.append(f"{mod}:{line} imports {t} (only viz/ imports {viz_only})")
    return bad


def _cycles_message(cycles: list[list[str]], graph) -> str:
    return "; ".join(" -> ".join(f"{a} (line {graph[a][b]})" for a, b in zip(c, c[1:])) + f" -> {c[-1]}"
                     for c in cycles)


def test_no_import_cycle():
    graph = import_graph(ROOT, PACKAGES)
    cycles = [c for c in find_cycles(graph) if tuple(sorted(set(c))) not in ALLOWED_CYCLES]
    assert not cycles, f"import cycle(s): {_cycles_message(cycles, graph)}"


def test_no_library_imports_a_stage_and_only_viz_imports_rerun():
    graph = import_graph(ROOT, PACKAGES)
    assert len(graph) > 100 and "pipeline.retrieval.methods" in graph  # the scan saw the tree
    bad = layer_violations(graph)
    assert not bad, "\n".join(bad)


def _write(root: Path, files: dict[str, str]) -> None:
    for name, text in files.items():
        p = root / name
        p.parent.mkdir(parents=True, exist_ok=True)
        p.write_text(text)


def test_the_checker_finds_a_lazy_cycle_a_relative_import_and_a_library_importing_a_stage(tmp_path):
    _write(tmp_path, {
        "pipeline/__init__.py": "",
        "pipeline/stages/__init__.py": "",
        "pipeline/stages/touch.py": "from pipeline.retrieval.index import part\n",
        "pipeline/retrieval/__init__.py": "",
        "pipeline/retrieval/index.py": "def part():\n    from pipeline.stages.touch import split  # lazy\n",
        "pipeline/retrieval/a.py": "from . import b\n",
        "pipeline/retrieval/b.py": "from .a import f\nimport numpy\n",
        "pipeline/retrieval/c.py": "from ..embedding import e\n",
        "pipeline/embedding/__init__.py": "",
        "pipeline/embedding/e.py": "import rerun as rr\n",
        "pipeline/logs/r.py": "from pipeline.export import lerobot_format\n",
        "pipeline/export/__init__.py": "",
        "pipeline/export/lerobot_format.py": "",
        "viz/__init__.py": "import rerun\n",
    })
    graph = import_graph(tmp_path, ("pipeline", "viz"))
    assert graph["pipeline.retrieval.c"] == {"pipeline.embedding.e": 1}  # relative, two levels
    assert "numpy" in graph["pipeline.retrieval.b"]
    cycles = find_cycles(graph)
    assert sorted(map(tuple, cycles)) == [
        ("pipeline.retrieval.a", "pipeline.retrieval.b", "pipeline.retrieval.a"),
        ("pipeline.retrieval.index", "pipeline.stages.touch", "pipeline.retrieval.index")]
    assert "pipeline.retrieval.index (line 2) -> pipeline.stages.touch (line 1) -> pipeline.retrieval.index" in \
        _cycles_message(cycles, graph)
    assert layer_violations(graph) == [
        "pipeline.embedding.e:1 imports rerun (only viz/ imports rerun)",
        "pipeline.logs.r:1 imports pipeline.export.lerobot_format (a library imports an upper layer; move the helper down)",
        "pipeline.retrieval.index:2 imports pipeline.stages.touch (a library imports an upper layer; move the helper down)"]
    # and with the cycle and the stage import gone, it passes
    _write(tmp_path, {"pipeline/retrieval/index.py": "def part():\n    pass\n", "pipeline/retrieval/b.py": "",
                      "pipeline/embedding/e.py": "", "pipeline/logs/r.py": ""})
    graph = import_graph(tmp_path, ("pipeline", "viz"))
    assert find_cycles(graph) == [] and layer_violations(graph) == []


def test_a_longer_cycle_is_reported_as_its_path():
    graph = {"a": {"b": 1}, "b": {"x": 4, "c": 2}, "c": {"a": 3}, "x": {}}
    assert find_cycles(graph) == [["a", "b", "c", "a"]]
    assert _cycles_message(find_cycles(graph), graph) == "a (line 1) -> b (line 2) -> c (line 3) -> a"
