"""The project config: one TOML file, overridden by flags (``--set a.b=c``).

Which file: ``--config FILE`` or ``HAND_CONFIG``; else a ``hand.toml`` in the working directory or
the nearest parent that has one (its folder is then the project root); else ``configs/demo.toml``
in the working directory; else the built-in defaults (``--config none`` asks for those). A file
may start from another with ``extends = "other.toml"`` (pipeline/config.py ``load_config_file``).

Sections: ``[dataset]`` raw log folders per role, ``[run]`` execution, ``[stages.<stage>]``
params per stage (validated against that stage's params dataclass when the graph is planned),
``[sim]`` and ``[demo]`` for the simulated world and the demo job.
"""
from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Mapping

from pipeline.config import build, check, load_config_file, merge, parse_set
from pipeline.errors import ConfigError


@dataclass(frozen=True)
class DatasetConfig:
    play: tuple[str, ...] = ("data/play",)  # folders of robot play logs
    demo: tuple[str, ...] = ("data/hand",)  # hand demos to adapt policies to
    probe: tuple[str, ...] = ()  # hand demos for retrieval robustness only (camera shift, OOD)


@dataclass(frozen=True)
class RunConfig:
    jobs: int = 2  # worker processes for per-log stages
    executor: str = "local"  # registered executor name: local, dask
    scheduler: str = "local"  # dask: scheduler address, or "local" for a LocalCluster
    viz: bool = True  # write a Rerun recording per (log, stage)
    progress: bool = True
    policy_seeds: int = 1  # fine-tune seeds per HAND/STRAP adapter, pooled in the policy report (benchmark: 3)
    # pretraining seeds (bases): base b >= 1 trains with seed b and repeats every fine-tune and evaluation
    # on it (nodes *.b<b>, their own trial seeds); the report pools over bases and gives their spread
    bases: int = 1
    # policy methods to fine-tune and evaluate (dags/graph.py POLICY_METHODS); empty = all of them.
    # base and blind are always evaluated; "hand" must be listed (the report compares against it)
    methods: tuple[str, ...] = ()

    def __post_init__(self):
        from dags.graph import POLICY_METHODS

        check(self.jobs >= 1, f"run.jobs must be >= 1, got {self.jobs}")
        check(self.policy_seeds >= 1, f"run.policy_seeds must be >= 1, got {self.policy_seeds}")
        check(self.bases >= 1, f"run.bases must be >= 1 (pretraining seeds), got {self.bases}")
        bad = [m for m in self.methods if m not in POLICY_METHODS]
        check(not bad, f"run.methods: unknown {bad}; the methods are {list(POLICY_METHODS)}")
        check(not self.methods or "hand" in self.methods, f"run.methods must include 'hand', got {list(self.methods)}")


@dataclass(frozen=True)
class ProjectConfig:
    dataset: DatasetConfig = field(default_factory=DatasetConfig)
    run: RunConfig = field(default_factory=RunConfig)
    stages: dict[str, dict[str, Any]] = field(default_factory=dict)
    sim: dict[str, Any] = field(default_factory=dict)
    demo: dict[str, Any] = field(default_factory=dict)
    root: str = "."  # folder relative paths are resolved against (the working directory, as in make)

    def resolve(self, p: str) -> Path:
        path = Path(p).expanduser()
        return path if path.is_absolute() else Path(self.root) / path

    def stage_params(self, stage_name: str) -> dict[str, Any]:
        return dict(self.stages.get(stage_name, {}))


PROJECT_FILE = "hand.toml"  # a project's own config, found in the working directory or a parent
DEFAULT_CONFIG = Path("configs") / "demo.toml"  # what `make demo` runs, when no hand.toml is found
NO_CONFIG = "none"  # --config none / HAND_CONFIG=none: the built-in defaults, whatever files exist


@dataclass(frozen=True)
class ConfigSource:
    """Which config file `hand` reads (None: the built-in defaults), why, and the project root."""

    path: Path | None
    why: str  # "--config", "HAND_CONFIG", "found", "default", or why the built-in defaults ("--config none", ...)
    root: str = "."  # relative dataset paths and the default store resolve here

    def describe(self, cwd: Path | None = None) -> str:
        """One line for stderr, e.g. ``config: configs/demo.toml (default)``."""
        if self.path is None:
            return f"config: built-in defaults ({self.why})"
        cwd = Path.cwd() if cwd is None else cwd
        try:
            shown = self.path.resolve().relative_to(cwd.resolve())
        except ValueError:  # outside the working directory: the whole path
            shown = self.path
        return f"config: {shown} ({self.why})"


def find_config(flag: str | None = None, env: Mapping[str, str] | None = None,
                cwd: Path | None = None) -> ConfigSource:
    """The project's config the way dvc finds dvc.yaml: ``flag`` (--config) or $HAND_CONFIG; else
    hand.toml here or in the nearest parent; else configs/demo.toml here; else built-in defaults."""
    env = os.environ if env is None else env
    cwd = Path.cwd() if cwd is None else Path(cwd)
    for value, why in ((flag, "--config"), (env.get("HAND_CONFIG"), "HAND_CONFIG")):
        if value:
            if value == NO_CONFIG:
                return ConfigSource(None, f"{why} {NO_CONFIG}")
            return ConfigSource(Path(value), why)
    for folder in (cwd, *cwd.parents):
        if (folder / PROJECT_FILE).is_file():
            root = "." if folder == cwd else str(folder)
            return ConfigSource(folder / PROJECT_FILE, "found", root)
    if (cwd / DEFAULT_CONFIG).is_file():
        return ConfigSource(DEFAULT_CONFIG, "default")
    return ConfigSource(None, f"no {PROJECT_FILE} or {DEFAULT_CONFIG} here")


def load_project(config: str | Path | None, sets: list[str] | None = None, root: str = ".",
                 **overrides: Any) -> ProjectConfig:
    """The ProjectConfig of file ``config`` (None: built-in defaults), then ``sets``, then ``overrides``."""
    raw: dict[str, Any] = {}
    if config is not None and str(config) == NO_CONFIG:  # as from --config none
        config = None
    if config:
        raw = load_config_file(config)
    raw = merge(raw, parse_set(sets or []))
    raw = merge(raw, {k: v for k, v in overrides.items() if v is not None})
    if root != ".":
        raw.setdefault("root", root)
    try:
        return build(ProjectConfig, raw, "config")
    except ConfigError as e:
        if not config:
            raise
        raise ConfigError(f"{config}: {e}") from None
