"""`hand stages [NAME ...] [--json]`: every stage with its schema, version, params and backends."""
from __future__ import annotations

import dataclasses
import inspect
import json
import re
from typing import Any

# unit suffixes of param names (STYLE: units live in names)
UNITS = {"_px": "px", "_s": "s", "_ns": "ns", "_deg": "deg", "_rad": "rad", "_rad_s": "rad/s", "_hz": "Hz",
         "_frac": "fraction", "_steps": "steps"}
_FIELD = re.compile(r"^\s+(\w+)\s*:[^=#]*=[^#]*#\s*(.*)$")


def add(sub) -> None:
    p = sub.add_parser("stages", help="list stages: output schema and version, params (defaults, units), backends",
                       description="Every stage of the graph: its version, the artefact schema it returns "
                       "(schemas/layouts.py, checked before storing), each param with its default, unit and "
                       "comment, the backends and which params each owns (only the selected backend's params "
                       "enter a run key), and the graph nodes that run it.")
    p.add_argument("names", nargs="*", metavar="STAGE", help="only these stages (default: all)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.set_defaults(func=main)


def comments(cls: type) -> dict[str, str]:
    """field -> its trailing ``# comment`` in the params class source (or a base's: a shared block,
    e.g. TrainingParams; the class's own comment wins)."""
    out: dict[str, str] = {}
    for c in reversed([c for c in cls.__mro__ if dataclasses.is_dataclass(c)]):
        try:
            src = inspect.getsource(c).splitlines()
        except (OSError, TypeError):
            continue
        out.update({m.group(1): m.group(2).strip() for m in map(_FIELD.match, src) if m})
    return out


def unit(name: str) -> str:
    return next((u for suf, u in sorted(UNITS.items(), key=lambda kv: -len(kv[0])) if name.endswith(suf)), "")


def describe(stage, node_names: list[str]) -> dict[str, Any]:
    from pipeline.config import to_dict
    from pipeline.params import owner, weight_fields

    cls = stage.params
    defaults = to_dict(cls())
    notes = comments(cls)
    params = [{"name": f.name, "default": defaults[f.name], "unit": unit(f.name), "doc": notes.get(f.name, ""),
               "backend": owner(cls, f.name), "weights": f.name in weight_fields(cls)}
              for f in dataclasses.fields(cls)]
    return {"stage": stage.name, "version": stage.version, "schema": stage.schema.name,
            "schema_version": stage.schema.version, "doc": stage.doc,
            "backends": list(getattr(cls, "BACKEND_FIELDS", {})), "nodes": node_names, "params": params}


def all_stages(names: list[str] | None = None) -> list[dict[str, Any]]:
    from dags.graph import GRAPH, load_stage
    from pipeline.errors import ConfigError

    by: dict[str, tuple[Any, list[str]]] = {}
    for node in GRAPH:
        stage = load_stage(node)
        by.setdefault(stage.name, (stage, []))[1].append(node.name)
    unknown = sorted(set(names or []) - set(by))
    if unknown:
        raise ConfigError(f"unknown stage(s) {', '.join(unknown)}; stages: {', '.join(by)}")
    return [describe(s, ns) for name, (s, ns) in by.items() if not names or name in names]


def main(args) -> int:
    rows = all_stages(args.names)
    if args.json:
        print(json.dumps(rows, indent=2))
        return 0
    for r in rows:
        print(f"{r['stage']} v{r['version']} -> {r['schema']} v{r['schema_version']}   {r['doc']}")
        print(f"  nodes: {', '.join(r['nodes'])}")
        if r["backends"]:
            print(f"  backends: {', '.join(r['backends'])} (a backend's params enter the run key only when selected)")
        for p in r["params"]:
            tag = f"[{p['backend']}] " if p["backend"] else ""
            notes = [x for x in (p["unit"], p["doc"], "weights: keyed by content" if p["weights"] else "") if x]
            doc = "  # " + "; ".join(notes) if notes else ""
            print(f"    {tag}{p['name']} = {json.dumps(p['default'])}{doc}")
        print()
    return 0
