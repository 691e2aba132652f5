"""`hand playset [advance]`: show or advance the play-set snapshot that pretraining reads."""
from __future__ import annotations

import json

from pipeline.cli.common import add_dataset_flags, project, store


def add(sub) -> None:
    p = sub.add_parser("playset", help="show or advance the play-set snapshot pretraining reads",
                       description="Pretraining reads a named snapshot of the play set, not every play log: "
                       "new play logs are indexed and retrieved from at once (`hand run`, `make reprocess`), "
                       "but the base policy is re-pretrained only after `hand playset advance`. The first run "
                       "snapshots the play logs it finds.")
    p.add_argument("action", nargs="?", choices=("show", "advance"), default="show",
                   help="show (default): the snapshot and the play logs not in it; advance: snapshot every play log")
    p.add_argument("--json", action="store_true", help="machine-readable output")
    add_dataset_flags(p)
    p.set_defaults(func=main)


def main(args) -> int:
    from pipeline import playset
    from pipeline.runner import Plan

    st = store(args)
    plan = Plan(st, project(args), ["ingest"])
    ids = sorted(lg.log_id for lg in plan.logs.get("play", []))
    changed = False
    snap = playset.current(st)
    if args.action == "advance":
        snap, changed = playset.advance(st, ids)
    have = set(snap["log_ids"]) if snap else set()
    out = {"snapshot": snap and {k: snap[k] for k in ("name", "created_unix")}, "n_logs": len(have),
           "new_logs": [i for i in ids if i not in have], "gone_logs": sorted(have - set(ids)), "changed": changed}
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    if snap is None:
        print(f"no play-set snapshot yet; the next `hand run` snapshots the {len(ids)} play logs found")
        return 0
    verb = "advanced to" if changed else ("unchanged:" if args.action == "advance" else "current:")
    print(f"play set {verb} {snap['name']} ({len(have)} logs)")
    if out["new_logs"]:
        print(f"  {len(out['new_logs'])} play log(s) not in it (retrieved from, not pretrained on); "
              f"`hand playset advance` adds them")
    if out["gone_logs"]:
        print(f"  {len(out['gone_logs'])} log(s) in it are no longer in the dataset")
    return 0
