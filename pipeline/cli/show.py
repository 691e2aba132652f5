"""`hand show KEY`: a record's metadata and lineage (run key or object id; prefixes work)."""
from __future__ import annotations

import json

from pipeline.cli.common import store
from pipeline.errors import StoreError


def add(sub) -> None:
    p = sub.add_parser("show", help="metadata and lineage of a run key or object id",
                       description="Print one record: node, stage version, log, params, output objects, the raw "
                       "logs it came from and its run time, then its lineage: the records that made its inputs, "
                       "down to the raw log hashes. Keys come from `hand status --json`.")
    p.add_argument("key", help="run key or output object id (a unique prefix of at least 6 chars is enough)")
    p.add_argument("--json", action="store_true", help="print the record as JSON")
    p.set_defaults(func=main)


def find_record(st, key: str) -> tuple[str, dict]:
    if len(key) < 6:
        raise StoreError(f"key {key!r} is too short; give at least 6 hex characters")
    hits = [(k, r) for k, r in st.iter_records()
            if k.startswith(key) or any(str(o).startswith(key) for o in r.get("objects", {}).values())]
    if not hits:
        raise StoreError(f"no record or object matches {key!r} in {st.url}. Fix: copy a key from `hand status --json`")
    if len(hits) > 1:
        raise StoreError(f"{key!r} matches {len(hits)} records; give more characters")
    return hits[0]


def lineage(st, rec: dict, depth: int = 0, seen: set | None = None) -> list[str]:
    """Indented tree: this record, then the records that produced its inputs, down to raw logs."""
    seen = seen if seen is not None else set()
    by_output = {r["objects"]["output"]: r for _, r in st.iter_records()} if depth == 0 else lineage.by_output
    lineage.by_output = by_output
    lines = [f"{'  ' * depth}{rec['node']} v{rec['version']} [{rec['label']}] key={rec['key'][:12]} "
             f"out={rec['objects']['output'][:12]}"]
    for name, ids in sorted(rec["inputs"].items()):
        oids = [ids] if isinstance(ids, str) else [o for _, o in ids]
        for oid in oids[:8]:
            up = by_output.get(oid)
            if up is None:
                lines.append(f"{'  ' * (depth + 1)}{name}: raw log {oid[:12]}")
            elif up["key"] not in seen:
                seen.add(up["key"])
                lines.extend(lineage(st, up, depth + 1, seen))
        if len(oids) > 8:
            lines.append(f"{'  ' * (depth + 1)}{name}: ... {len(oids) - 8} more")
    return lines


def main(args) -> int:
    st = store(args)
    key, rec = find_record(st, args.key)
    if args.json:
        print(json.dumps(rec, indent=1))
        return 0
    print(f"key      {key}\nnode     {rec['node']} (stage {rec['stage']} v{rec['version']})\n"
          f"log      {rec['label']}\nschema   {rec['schema'][0]} v{rec['schema'][1]}\n"
          f"params   {json.dumps(rec['params'], sort_keys=True)}\nobjects  {json.dumps(rec['objects'])}\n"
          f"raw logs {', '.join(r[:12] for r in rec['raw'])}\nseconds  {rec['seconds']}")
    print("lineage:")
    for line in lineage(st, rec):
        print("  " + line)
    return 0
