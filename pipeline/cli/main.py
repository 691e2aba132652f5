"""`hand`: the HAND pipeline's command line. `hand --help` lists the commands."""
from __future__ import annotations

import argparse
import importlib
import os
import sys

from pipeline.errors import HandError

# Command modules under pipeline/cli/, in --help order.
COMMANDS = ("run", "status", "show", "store", "view", "watch", "report", "demo", "adapt", "export", "deploy", "sim",
            "stages", "playset")


def version() -> str:
    from importlib.metadata import PackageNotFoundError
    from importlib.metadata import version as installed

    try:
        return installed("hand-pipeline")
    except PackageNotFoundError:  # run from a source tree without an install
        return "unknown (not installed)"


def parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(
        prog="hand",
        description="HAND: teach a robot a new task from one human hand video, by retrieving matching "
        "robot play data and LoRA fine-tuning a pretrained policy. Every step is a cached stage.",
        epilog="""which config (the first that applies):
  1. --config FILE, else env HAND_CONFIG  (--config none: the built-in defaults)
  2. hand.toml in this folder or the nearest parent that has one; that folder is the
     project root (relative paths and the default store resolve there)
  3. configs/demo.toml in this folder (what `make demo` runs)
  4. the built-in defaults
A config may start from another: extends = "demo.toml" (relative to the file), then
lists only what differs. Commands that read the config say which on stderr, e.g.
  config: configs/demo.toml (default)

typical use: hand run (incremental), hand status, hand view KEY,
  hand report retrieval --json. See README.md.""",
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("--store", default=None,
                   help="content-addressed store: a folder or s3://bucket/prefix "
                        "(default: env HAND_STORE, else .hand/store in the project root)")
    p.add_argument("--config", default=None,
                   help="TOML config with [dataset], [run], [stages.*], [sim], [demo]; 'none' for the "
                        "built-in defaults (default: env HAND_CONFIG, else hand.toml found upwards, "
                        "else configs/demo.toml; see below)")
    p.add_argument("--version", action="version", version=f"hand {version()}")
    p.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                   help="override one config value, e.g. --set stages.retrieve.k=10 (repeatable)")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", required=True)
    for name in COMMANDS:
        try:
            mod = importlib.import_module(f"pipeline.cli.{name}")
        except ModuleNotFoundError as e:
            if e.name == f"pipeline.cli.{name}":
                continue
            raise
        mod.add(sub)
    return p


def main(argv: list[str] | None = None) -> int:
    args = parser().parse_args(argv)
    try:
        rc = args.func(args)
        sys.stdout.flush()  # a closed pipe shows here, not in the interpreter's exit
    except BrokenPipeError:  # the reader left early (`hand status --json | head`): stop quietly, like git
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())  # nothing left to flush at exit
        return 141  # 128 + SIGPIPE
    except HandError as e:
        print(f"error: {e}", file=sys.stderr)
        return e.exit_code
    except KeyboardInterrupt:
        print("interrupted; finished work is kept, re-run to continue", file=sys.stderr)
        return 130
    return int(rc or 0)


if __name__ == "__main__":
    sys.exit(main())
