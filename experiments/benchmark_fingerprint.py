"""Are two `make benchmark` runs the same, array for array? (issue 11: "two runs print identical tables")

`report policy` tables compare only success counts. This compares every array of the pretrained
base, every fine-tune and every evaluation (per-trial success, progress, closest approach) of two
stores that ran the benchmark, so a difference shows even where the counts agree.

Run `fingerprint` inside each clone (its own code resolves its own run keys), then `compare`:

    cd CLONE_A && .venv/bin/python experiments/benchmark_fingerprint.py fingerprint A.json
    cd CLONE_B && .venv/bin/python experiments/benchmark_fingerprint.py fingerprint B.json
    .venv/bin/python experiments/benchmark_fingerprint.py compare A.json B.json
"""
from __future__ import annotations

import argparse
import hashlib
import json
import sys
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

PREFIXES = ("pretrain", "finetune.", "evaluate.")


def fingerprint(config: str, store: str, out: str) -> None:
    from pipeline.runner import graph_of
    from pipeline.project import load_project
    from pipeline.runner import status
    from schemas.artefact import Artefact
    from stores import open_store

    cfg = load_project(config, ["run.viz=false"])
    st = open_store(store)
    names = [n.name for n in graph_of(cfg) if n.name.startswith(PREFIXES)]
    plan = status(st, cfg, names)
    prints = {}
    for n in names:
        for lid, o in plan.out[n].items():
            arrays = Artefact.from_bytes(st.get(o.output)).arrays if o.output else None
            prints[f"{n}/{lid[:12]}"] = None if arrays is None else {
                k: hashlib.sha256(v.tobytes()).hexdigest()[:16] for k, v in sorted(arrays.items())}
    Path(out).write_text(json.dumps(prints, indent=0, sort_keys=True))
    print(f"{len(prints)} artefacts ({sum(v is None for v in prints.values())} not built) -> {out}")


def compare(a_path: str, b_path: str) -> int:
    a, b = (json.loads(Path(p).read_text()) for p in (a_path, b_path))
    only = sorted(set(a) ^ set(b))
    missing = sorted(k for k in set(a) & set(b) if a[k] is None or b[k] is None)
    diff = sorted(k for k in set(a) & set(b) if k not in missing and a[k] != b[k])
    print(f"{len(set(a) & set(b)) - len(diff) - len(missing)} of {len(set(a) & set(b))} artefacts identical in "
          f"every array; {len(diff)} differ; {len(missing)} not built in one run; {len(only)} in one run only")
    for k in diff:
        names = sorted(x for x in set(a[k]) | set(b[k]) if a[k].get(x) != b[k].get(x))
        print(f"  differs: {k}: {len(names)} array(s), e.g. {names[:4]}")
    for k in only[:20]:
        print(f"  in one run only: {k}")
    return 1 if diff or missing or only else 0


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    sub = ap.add_subparsers(dest="cmd", required=True)
    f = sub.add_parser("fingerprint", help="sha256 of every array of the benchmark's base, fine-tunes and evaluations")
    f.add_argument("out")
    f.add_argument("--config", default="configs/benchmark.toml")
    f.add_argument("--store", default=".hand/store")
    c = sub.add_parser("compare", help="which artefacts of two fingerprints differ (exit 1 if any)")
    c.add_argument("a")
    c.add_argument("b")
    args = ap.parse_args()
    if args.cmd == "fingerprint":
        fingerprint(args.config, args.store, args.out)
        return 0
    return compare(args.a, args.b)


if __name__ == "__main__":
    sys.exit(main())
