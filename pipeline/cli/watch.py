"""`hand watch --interval S`: poll the raw folders and process new logs as they land."""
from __future__ import annotations

import sys
import time

from pipeline.cli.common import add_dataset_flags, project, store


def add(sub) -> None:
    p = sub.add_parser("watch", help="process new raw logs as they appear (or --once, for cron)",
                       description="Every --interval seconds, look for new or changed raw logs in the dataset "
                       "folders and bring TARGETs up to date for them (logs are identified by content, so only new "
                       "work runs). Ctrl-C stops it; --once does one pass (what `make reprocess` runs from cron).")
    p.add_argument("targets", nargs="*", metavar="TARGET", help="nodes or prefixes to build (default: all)")
    p.add_argument("--interval", type=float, default=30.0, help="seconds between polls (default 30)")
    p.add_argument("--once", action="store_true", help="one pass, then exit (what `make reprocess` does)")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from pipeline.runner import failed, run

    st, cfg = store(args), project(args)
    rc = 0
    try:
        while True:
            plan = run(st, cfg, args.targets, echo=lambda m: print(m, flush=True))
            rc = 1 if failed(plan) else 0
            if args.once:
                return rc
            time.sleep(args.interval)
    except KeyboardInterrupt:  # Ctrl-C while sleeping or mid-run: stored artefacts are whole (atomic writes)
        print("stopped", file=sys.stderr, flush=True)
        return rc
