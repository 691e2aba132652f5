"""Helpers shared by CLI commands: open the store and the config from the global flags."""
from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path
from typing import Any

from pipeline.project import ConfigSource, ProjectConfig, find_config, load_project

DEFAULT_STORE = ".hand/store"  # under the project root


def add_dataset_flags(p: argparse.ArgumentParser, run_flags: bool = True) -> None:
    """--play/--hand/--probe; with ``run_flags`` (commands that run stages) also -j, --executor, --scheduler, --no-viz."""
    p.add_argument("--play", action="append", metavar="DIR", help="play-log folder (repeatable; replaces [dataset] play)")
    p.add_argument("--hand", action="append", metavar="DIR", help="hand-demo folder (repeatable; replaces [dataset] demo)")
    p.add_argument("--probe", action="append", metavar="DIR", help="retrieval-only hand demos (camera shift, OOD)")
    if not run_flags:
        return
    p.add_argument("-j", "--jobs", type=int, help="worker processes (default: [run] jobs = 2)")
    p.add_argument("--executor", help="executor: local (default) or dask")
    p.add_argument("--scheduler", help="dask scheduler address, or 'local' to start a LocalCluster")
    p.add_argument("--no-viz", action="store_true", help="skip writing Rerun recordings")


def config_source(args: argparse.Namespace) -> ConfigSource:
    """Which config this command reads (pipeline/project.py ``find_config``), found once per command."""
    if getattr(args, "_config_source", None) is None:
        args._config_source = find_config(getattr(args, "config", None))
    return args._config_source


def project(args: argparse.Namespace, extra: dict[str, Any] | None = None) -> ProjectConfig:
    """The project config from the config file (``config_source``), --set and the dataset/run flags
    (plus ``extra`` overrides). Says on stderr, once, which file it read (stdout stays clean for --json)."""
    src = config_source(args)
    if not getattr(args, "_config_said", False):
        print(src.describe(), file=sys.stderr)
        args._config_said = True
    over: dict[str, Any] = dict(extra or {})
    ds = {k: v for k, v in (("play", getattr(args, "play", None)), ("demo", getattr(args, "hand", None)),
                            ("probe", getattr(args, "probe", None))) if v}
    if ds:
        over["dataset"] = ds
    run = {k: v for k, v in (("jobs", getattr(args, "jobs", None)), ("executor", getattr(args, "executor", None)),
                             ("scheduler", getattr(args, "scheduler", None))) if v is not None}
    if getattr(args, "no_viz", False):
        run["viz"] = False
    if run:
        over["run"] = run
    from pipeline.config import merge, parse_set

    sets = parse_set(args.sets)
    return load_project(src.path, None, src.root, **merge(sets, over))


def store(args: argparse.Namespace):
    from stores import open_store

    url = getattr(args, "store", None) or os.environ.get("HAND_STORE")
    if not url:  # the project root's: .hand/store beside a hand.toml found in a parent folder
        url = str(Path(config_source(args).root) / DEFAULT_STORE)
    return open_store(url)
