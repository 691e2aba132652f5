"""`hand status [--json]`: per stage and log, one of done, stale, failed or pending."""
from __future__ import annotations

import json

from pipeline.cli.common import add_dataset_flags, project, store


def add(sub) -> None:
    p = sub.add_parser("status", help="show done / stale / failed / pending per stage and log",
                       description="Plan the graph against the store without running anything and print, per "
                       "node, how many logs are done, stale (inputs or params changed), failed (with the error) "
                       "or pending. --json gives every (node, log) with its run key, for `hand show` and `hand view`.")
    p.add_argument("targets", nargs="*", metavar="TARGET", help="nodes or prefixes to report (default: all)")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    p.add_argument("-v", "--verbose", action="store_true", help="list every log, not only counts")
    add_dataset_flags(p, run_flags=False)  # status runs nothing: no -j, --executor, --no-viz
    p.set_defaults(func=main)


def main(args) -> int:
    from pipeline.runner import status

    plan = status(store(args), project(args), args.targets)
    if args.json:
        out = {node: {oc.label: {"state": oc.state, "key": oc.key, "error": oc.error, "log": oc.part}
                      for oc in outs.values()} for node, outs in plan.out.items()}
        print(json.dumps(out, indent=1))
        return 0
    for node, outs in plan.out.items():
        counts: dict[str, int] = {}
        for oc in outs.values():
            counts[oc.state] = counts.get(oc.state, 0) + 1
        summary = ", ".join(f"{n} {s}" for s, n in sorted(counts.items())) or "no logs"
        print(f"{node:<18} {summary}")
        for oc in outs.values():
            if args.verbose or oc.state == "failed":
                line = f"    {oc.state:<8} {oc.label}"
                if oc.error and oc.state == "failed":
                    line += f": {oc.error}"
                print(line)
    return 0
