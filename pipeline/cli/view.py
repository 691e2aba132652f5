"""`hand view KEY`: open a stage's Rerun recording, or print where it was written."""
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
    p = sub.add_parser("view", help="open the Rerun recording of a (log, stage) run")
    p.add_argument("key", help="run key or output id (prefix ok), from `hand status --json`")
    p.add_argument("--out", default=".hand/recordings", help="folder to write the .rrd to")
    p.add_argument("--print", dest="print_only", action="store_true", help="only print the .rrd path")
    p.set_defaults(func=main)


def main(args) -> int:
    st = store(args)
    key, rec = find_record(st, args.key)
    oid = rec["objects"].get("recording")
    if not oid:
        raise StoreError(f"{rec['node']} [{rec['label']}] has no recording (stage has no recorder, or run with --no-viz)")
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / f"{rec['node']}-{rec['label'].replace('/', '_')}-{key[:8]}.rrd"
    path.write_bytes(st.get(oid))
    viewer = shutil.which("rerun")
    display = os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")
    headless = sys.platform.startswith("linux") and not display
    if args.print_only or viewer is None or headless:  # no viewer can open here: say where the file is
        print(path)
        return 0
    try:
        subprocess.Popen([viewer, str(path)])
        print(f"opened {path} in the Rerun viewer")
    except OSError:
        print(path)
    return 0
