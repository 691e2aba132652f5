"""Binding schemas: check an artefact against its declared layout before it is stored.

A layout (``schemas/layouts.py``) writes each array as ``"dtype (shape) meaning"``. The checker
reads that: the dtype must match, the rank must match and every literal dimension (the ``3`` in
``(T, H, W, 3)``) must match; named dimensions (``T``, ``S+1``) are free. Names with ``<...>``
are patterns (``frames/<camera>``) that may match zero or more arrays. A description starting
with ``e.g.`` is advisory (only the name is checked); one containing ``(optional)`` or
``(play only)`` may be absent. Every meta key is required unless its meaning contains
``(optional)``; an array or meta key the layout does not declare is an error (that is drift).
"""
from __future__ import annotations

import re
from dataclasses import dataclass

import numpy as np

from pipeline.errors import StageError
from schemas.layouts import Schema

_SPEC = re.compile(r"^\s*([a-z]+[0-9]*)\s*\(([^)]*)\)")
OPTIONAL_MARKS = ("(optional)", "(play only)")


@dataclass(frozen=True)
class ArraySpec:
    pattern: re.Pattern
    dtype: str | None  # None: advisory ("e.g.")
    dims: tuple[str, ...] | None  # one entry per axis, "T" or "3"
    optional: bool


def _pattern(name: str) -> re.Pattern:
    return re.compile("^" + re.sub(r"<[^>]+>", "[^/]+", re.escape(name)) + "$")  # <camera> -> one path part


def array_specs(s: Schema) -> dict[str, ArraySpec]:
    out = {}
    for name, desc in s.arrays.items():
        optional = "<" in name or any(m in desc for m in OPTIONAL_MARKS)
        m = None if desc.lstrip().startswith("e.g.") else _SPEC.match(desc)
        dims = tuple(d.strip() for d in m.group(2).split(",") if d.strip()) if m else None
        out[name] = ArraySpec(_pattern(name), m.group(1) if m else None, dims, optional)
    return out


def required_meta(s: Schema) -> list[str]:
    return [k for k, v in s.meta.items() if "(optional)" not in v]


def problems(s: Schema, arrays: dict[str, np.ndarray], meta: dict) -> list[str]:
    """Every way (arrays, meta) departs from ``s``; empty when it conforms."""
    specs = array_specs(s)
    out: list[str] = []
    seen: set[str] = set()
    for key, a in arrays.items():
        hit = key if key in specs else next((n for n, sp in specs.items() if sp.pattern.match(key)), None)
        if hit is None:
            out.append(f"array {key!r} is not in the layout (declared: {', '.join(specs) or 'none'})")
            continue
        seen.add(hit)
        sp = specs[hit]
        if sp.dtype is not None and np.dtype(a.dtype).name != sp.dtype:
            out.append(f"array {key!r} has dtype {a.dtype}, layout says {sp.dtype}")
        if sp.dims is not None:
            if a.ndim != len(sp.dims):
                out.append(f"array {key!r} has shape {a.shape} (rank {a.ndim}), layout says ({', '.join(sp.dims)})")
            else:
                for axis, (d, n) in enumerate(zip(sp.dims, a.shape)):
                    if d.isdigit() and int(d) != n:
                        out.append(f"array {key!r} axis {axis} has size {n}, layout says {d}")
    for n, sp in specs.items():
        if not sp.optional and n not in seen:
            out.append(f"array {n!r} is missing")
    for k in required_meta(s):
        if k not in meta:
            out.append(f"meta key {k!r} is missing")
    for k in meta:
        if k not in s.meta:
            out.append(f"meta key {k!r} is not in the layout (declared: {', '.join(s.meta)})")
    return out


def check_artefact(stage: str, declared: Schema, art) -> None:
    """Raise StageError unless ``art`` is exactly the ``declared`` layout (name, version, fields)."""
    where = f"stage {stage!r} output (schema {declared.name} v{declared.version}, schemas/layouts.py)"
    if (art.schema, art.version) != (declared.name, declared.version):
        raise StageError(f"{where}: the artefact says {art.schema} v{art.version}. "
                         f"Fix: return the schema constant's name and version from the stage")
    found = problems(declared, art.arrays, art.meta)
    if found:
        raise StageError(f"{where}: {'; '.join(found)}. Fix: make the stage write the layout, or change the "
                         f"layout and bump its version (and the stage's)")
