"""`hand report tracking|retrieval|policy [--json]`: build a report stage and print it;
`--from FILE.json`: print the Markdown of a saved report's JSON instead (docs/results/, `make results`)."""
from __future__ import annotations

import json
from pathlib import Path

from pipeline.cli.common import add_dataset_flags, project, store
from pipeline.errors import HandError


def add(sub) -> None:
    p = sub.add_parser("report", help="print a report (builds it first if needed)",
                       description="Build report_NAME and what it needs (cached), print its Markdown table and "
                       "write NAME.json, NAME.md and NAME.png to --out. tracking: track error and boundary F1; "
                       "retrieval: relevant of the top K per task and method; policy: successes per task and method.")
    p.add_argument("name", choices=["tracking", "retrieval", "policy"], help="which report")
    p.add_argument("--json", action="store_true", help="print the JSON only")
    p.add_argument("--out", default="reports", help="folder for the Markdown table and PNG plot")
    p.add_argument("--from", dest="from_json", metavar="FILE.json",
                   help="render this saved report JSON (what --json printed) as Markdown; reads no store or config")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def render(name: str, path: str) -> str:
    """The Markdown that report NAME's stage writes, from a JSON it printed (`--json`) and saved at ``path``."""
    import importlib

    try:
        js = json.loads(Path(path).read_text())
    except FileNotFoundError:
        raise HandError(f"report JSON {path} not found. Fix: pass the file `hand report {name} --json` wrote") from None
    except json.JSONDecodeError as e:
        raise HandError(f"{path}: not JSON ({e}). Fix: pass the file `hand report {name} --json` wrote") from None
    try:
        return importlib.import_module(f"pipeline.stages.report_{name}").render(js)
    except (KeyError, TypeError) as e:
        raise HandError(f"{path}: not a {name} report's JSON (no {e}). Fix: pass `hand report {name} --json`'s output") from None


def main(args) -> int:
    from pipeline.runner import DATASET, run
    from schemas.artefact import Artefact

    if args.from_json:
        print(render(args.name, args.from_json), end="")
        return 0
    st = store(args)
    node = f"report_{args.name}"
    plan = run(st, project(args), [node], echo=lambda m: None if args.json else print(m))
    oc = plan.out[node][DATASET]
    if oc.output is None:
        raise HandError(f"report {args.name} could not be built ({oc.state}: {oc.error}). See `hand status`")
    art = Artefact.from_bytes(st.get(oc.output))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    (out / f"{args.name}.json").write_text(json.dumps(art.meta["json"], indent=1))
    (out / f"{args.name}.md").write_text(art.meta["markdown"])
    if "png" in art.arrays:
        (out / f"{args.name}.png").write_bytes(art.arrays["png"].tobytes())
    if args.json:
        print(json.dumps(art.meta["json"]))
    else:
        print(art.meta["markdown"])
        print(f"(written to {out}/{args.name}.{{json,md,png}})")
    return 0
