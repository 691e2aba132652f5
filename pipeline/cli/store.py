"""`hand store verify|gc`: store maintenance."""
from __future__ import annotations

import sys

from pipeline.cli.common import store


def add(sub) -> None:
    p = sub.add_parser("store", help="verify or garbage-collect the store",
                       description="Maintain the content-addressed store given by --store: `verify` re-hashes every "
                       "object, `gc` removes objects that no record references.")
    s = p.add_subparsers(dest="store_cmd", required=True, metavar="ACTION")
    v = s.add_parser("verify", help="re-hash every object; exit 1 naming any corrupt ones",
                     description="Re-hash every object and compare it with its name; exit 1 naming any corrupt ones.")
    v.set_defaults(func=verify)
    g = s.add_parser("gc", help="remove objects no record references",
                     description="Remove objects that no record references (outputs and recordings of runs are kept).")
    g.add_argument("--dry-run", action="store_true", help="list what would be removed")
    g.add_argument("--min-age", type=float, default=900.0, metavar="S",
                   help="keep unreferenced objects younger than S seconds: a running `hand run` may be about "
                        "to reference them (default 900; 0 when nothing else runs)")
    g.set_defaults(func=gc)


def verify(args) -> int:
    st = store(args)
    bad = st.verify()
    n = sum(1 for _ in st.iter_objects())
    for oid in bad:
        print(f"CORRUPT {oid}", file=sys.stderr)
    if bad:
        print(f"{len(bad)} of {n} objects are corrupt. Fix: `hand store gc` cannot repair them; delete the "
              f"records that name them (see `hand show OID`) and re-run `hand run`", file=sys.stderr)
        return 1
    print(f"ok: {n} objects verified")
    return 0


def gc(args) -> int:
    st = store(args)
    dead = st.gc(dry_run=args.dry_run, min_age_s=args.min_age)
    if hasattr(st, "clean_tmp") and not args.dry_run:  # leftovers of killed writers
        import inspect

        kw = {"min_age_s": args.min_age} if "min_age_s" in inspect.signature(st.clean_tmp).parameters else {}
        st.clean_tmp(**kw)
    for oid in dead:
        print(("would remove " if args.dry_run else "removed ") + oid)
    print(f"{len(dead)} unreferenced object(s) {'found' if args.dry_run else 'removed'}")
    return 0
