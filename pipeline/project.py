"""The project config: one TOML file (``--config``), overridden by flags (``--set a.b=c``).

Sections: ``[dataset]`` raw log folders per role, ``[run]`` execution, ``[stages.<stage>]``
params per stage (validated against that stage's params dataclass when the graph is planned),
``[sim]`` and ``[demo]`` for the simulated world and the demo job.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from pipeline.config import build, check, load_toml, merge, parse_set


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
    # policy methods to fine-tune and evaluate (dags/graph.py POLICY_METHODS); empty = all of them.
    # base and blind are always evaluated; "hand" must be listed (the report compares against it)
    methods: tuple[str, ...] = ()

    def __post_init__(self):
        from dags.graph import POLICY_METHODS

        check(self.jobs >= 1, f"run.jobs must be >= 1, got {self.jobs}")
        check(self.policy_seeds >= 1, f"run.policy_seeds must be >= 1, got {self.policy_seeds}")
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


def load_project(config: str | None, sets: list[str] | None = None, **overrides: Any) -> ProjectConfig:
    raw: dict[str, Any] = {}
    if config:
        raw = load_toml(config)
    raw = merge(raw, parse_set(sets or []))
    raw = merge(raw, {k: v for k, v in overrides.items() if v is not None})
    return build(ProjectConfig, raw, "config")
