"""`hand view LOG|KEY`: open a log's Rerun journey (every stage of it on one timeline), or one
stage's recording; with no viewer (or --print), print where the .rrd was written."""
from __future__ import annotations

import os
import shutil
import subprocess
import sys
from pathlib import Path

from pipeline.cli.common import store
from pipeline.cli.show import find_record
from pipeline.errors import StoreError


def add(sub) -> None:
    p = sub.add_parser("view", help="open a log's Rerun journey, or one stage's recording",
                       description="LOG (a log's file name, its path, its `name@id` label or a prefix of its "
                       "content id): every stage of that log in one recording and one timeline: frames, query "
                       "point, track, segments, paths, embeddings, retrieval hits, fine-tuning and rollouts. "
                       "KEY (a run key or output id from `hand status --json`): that stage's recording, with "
                       "the log's frames. Headless (no DISPLAY) or --print: only print the .rrd path.")
    p.add_argument("key", metavar="LOG|KEY", help="log name (e.g. hand_press_button_s1000.mcap) or run key (prefix ok)")
    p.add_argument("--out", default=".hand/recordings", help="folder to write the .rrd to")
    p.add_argument("--print", dest="print_only", action="store_true", help="only print the .rrd path")
    p.set_defaults(func=main)


def find_log(st, name: str) -> tuple[str, str] | None:
    """(log id, label) of the one log whose name, path, label or id prefix is ``name``; None if none."""
    logs = {r["log"]: r["label"] for _, r in st.iter_records() if r.get("log")}
    base = Path(name).name
    hits = sorted({lid for lid, label in logs.items()
                   if base in (label, label.split("@")[0], Path(label.split("@")[0]).stem)
                   or (len(name) >= 6 and lid.startswith(name))})
    if len(hits) > 1:
        raise StoreError(f"{name!r} names {len(hits)} logs ({', '.join(logs[h] for h in hits[:5])}). "
                         "Fix: give the `name@id` label from `hand status -v`")
    return (hits[0], logs[hits[0]]) if hits else None


def log_records(st, log_id: str) -> list[dict]:
    """Per node, the record of the log's current run (its ref), else its latest, oldest first."""
    by_node: dict[str, list[dict]] = {}
    for _, r in st.iter_records():
        if r.get("log") == log_id and r.get("objects", {}).get("recording"):
            by_node.setdefault(r["node"], []).append(r)
    out = []
    for node, recs in by_node.items():
        ref = st.get_ref(f"{node}/{log_id}")
        cur = [r for r in recs if r["key"] == ref]
        out.append(cur[0] if cur else max(recs, key=lambda r: r.get("created_unix", 0)))
    return sorted(out, key=lambda r: r.get("created_unix", 0))


def write_journey(st, log_id: str, recs: list[dict], path: Path) -> list[str]:
    from viz.journey import journey

    return journey([st.get(r["objects"]["recording"]) for r in recs], log_id, str(path))


def main(args) -> int:
    st = store(args)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    log = find_log(st, args.key)
    if log is not None:
        log_id, label = log
        recs = log_records(st, log_id)
        if not recs:
            raise StoreError(f"log {label} has no recordings in {st.url}. Fix: `hand run` without --no-viz")
        path = out / f"journey-{label.split('@')[0].replace('/', '_')}-{log_id[:8]}.rrd"
        write_journey(st, log_id, recs, path)
        print(f"journey of {label}: {', '.join(r['node'] for r in recs)}", file=sys.stderr)
    else:
        key, rec = find_record(st, args.key)
        oid = rec["objects"].get("recording")
        if not oid:
            raise StoreError(f"{rec['node']} [{rec['label']}] has no recording (stage has no recorder, or run with --no-viz)")
        path = out / f"{rec['node']}-{rec['label'].replace('/', '_')}-{key[:8]}.rrd"
        frames = [r for r in log_records(st, rec["log"]) if r["node"] == "ingest"] if rec.get("log") else []
        if frames and rec["node"] != "ingest":  # point and track draw on the log's frames
            write_journey(st, rec["log"], frames + [rec], path)
        else:
            path.write_bytes(st.get(oid))
    return open_viewer(path, args.print_only)


def open_viewer(path: Path, print_only: bool) -> int:
    viewer = shutil.which("rerun")
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    headless = sys.platform.startswith("linux") and not display
    if print_only or viewer is None or headless:  # no viewer can open here: say where the file is
        print(path)
        return 0
    try:
        subprocess.Popen([viewer, str(path)])
        print(f"opened {path} in the Rerun viewer")
    except OSError:
        print(path)
    return 0
