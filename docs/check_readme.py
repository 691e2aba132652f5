"""Run the README's quick commands and fail on the first that exits non-zero.

A quick command is a line of a ```sh block that comes right after a ``<!-- check -->`` line (blank
lines between are allowed). Each line runs in bash from the repository root, with the directory of
the Python running this script first on PATH (so ``hand`` is that environment's), against whatever
store and data are there (run it after ``make demo``). Lines starting with ``#`` are skipped.

    .venv/bin/python docs/check_readme.py            # or: make check-readme
    .venv/bin/python docs/check_readme.py --list     # print the commands only
"""
from __future__ import annotations

import argparse
import os
import re
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
MARK = "<!-- check -->"
FENCE = re.compile(r"^```(\w*)\s*$")


def quick_commands(text: str) -> list[tuple[int, str]]:
    """-> [(README line number, command)] of the ```sh blocks marked ``<!-- check -->``."""
    out: list[tuple[int, str]] = []
    lines = text.splitlines()
    armed, i = False, 0
    while i < len(lines):
        line = lines[i].strip()
        fence = FENCE.match(line)
        if line == MARK:
            armed = True
        elif fence and armed:
            if fence.group(1) != "sh":
                raise ValueError(f"README line {i + 1}: a {MARK} block must be ```sh, got ```{fence.group(1)}")
            i += 1
            while i < len(lines) and not FENCE.match(lines[i].strip()):
                cmd = lines[i].strip()
                if cmd and not cmd.startswith("#"):
                    out.append((i + 1, cmd))
                i += 1
            armed = False
        elif line and armed:
            raise ValueError(f"README line {i + 1}: {MARK} must be followed by a ```sh block")
        elif fence:  # an unmarked block: skip to its end
            i += 1
            while i < len(lines) and not FENCE.match(lines[i].strip()):
                i += 1
        i += 1
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--readme", default=str(ROOT / "README.md"))
    ap.add_argument("--list", action="store_true", help="print the commands, run nothing")
    ap.add_argument("--timeout", type=float, default=300.0, help="seconds per command")
    args = ap.parse_args(argv)
    cmds = quick_commands(Path(args.readme).read_text())
    if not cmds:
        print(f"no {MARK} blocks in {args.readme}", file=sys.stderr)
        return 1
    if args.list:
        print("\n".join(c for _, c in cmds))
        return 0
    env = {**os.environ, "PATH": f"{Path(sys.executable).parent}{os.pathsep}{os.environ.get('PATH', '')}"}
    for line, cmd in cmds:
        t0 = time.monotonic()
        try:
            r = subprocess.run(["bash", "-o", "pipefail", "-c", cmd], cwd=ROOT, env=env, capture_output=True,
                               text=True, timeout=args.timeout)
        except subprocess.TimeoutExpired:
            print(f"FAIL README line {line}: `{cmd}` ran past {args.timeout:g} s", file=sys.stderr)
            return 1
        if r.returncode != 0:
            print(f"FAIL README line {line}: `{cmd}` exited {r.returncode}\n{r.stderr[-3000:]}", file=sys.stderr)
            return 1
        print(f"ok  {time.monotonic() - t0:5.1f} s  {cmd}")
    print(f"{len(cmds)} README commands ran")
    return 0


if __name__ == "__main__":
    sys.exit(main())
