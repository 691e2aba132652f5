"""`hand run [TARGET ...]`: bring stages up to date (incremental, cached by content)."""
from __future__ import annotations

import sys

from pipeline.cli.common import add_dataset_flags, project, store


def add(sub) -> None:
    p = sub.add_parser("run", help="run stages that are not up to date",
                       description="Run TARGETs (node names such as ingest, track, retrieve.strap, or a "
                       "prefix such as retrieve) and everything they need. Up-to-date (stage, log) pairs are "
                       "skipped. A bad log is quarantined: the others complete and the exit code is 1.")
    p.add_argument("targets", nargs="*", metavar="TARGET", help="nodes to build (default: all)")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from pipeline.runner import failed, run

    cfg = project(args)
    plan = run(store(args), cfg, args.targets, echo=lambda m: print(m, flush=True))
    bad = failed(plan)
    if bad:
        print(f"{len(bad)} task(s) failed; see `hand status` for the errors. Other logs completed.", file=sys.stderr)
        return 1
    return 0
