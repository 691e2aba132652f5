"""What a stage is: a pure function with a name, a version, typed params, inputs and an output.

A stage never opens the store. The runner loads its inputs, calls ``run(params, inputs)`` (or
``run(params, inputs, ctx)`` for a stage declared ``takes_context=True``: how the task runs, e.g.
step bars, never what it computes) and stores the returned artefact. Bump ``version`` whenever the output for the same inputs changes;
that changes the run key, so every cached result of the old version becomes stale.

Register a stage with ``STAGES.add(Stage(...))`` in its module under ``pipeline/stages/``;
``dags/graph.py`` decides where it sits in the graph.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, Literal, Mapping

from pipeline.registry import Registry
from schemas.artefact import Artefact
from schemas.layouts import SCHEMAS, Schema

LogKind = Literal["play", "hand"]


@dataclass(frozen=True)
class RawLog:
    """A raw input log as the ``ingest``-like stages see it. ``log_id`` is its content hash."""

    path: Path
    log_id: str  # sha256 of the file (or of a bag folder's files), never of the path
    kind: LogKind
    role: str = "play"  # dataset role: play, demo or probe
    error: str | None = None  # set when the folder entry cannot be read; the runner quarantines it


# What a stage's run function receives for each declared input:
#   scope "same"  -> the Artefact of the same log (or a RawLog for input "raw")
#   scope "play"/"hand"/"all" -> dict[log_id, Artefact] over every log of that kind that succeeded
#   scope "one"   -> the single Artefact of a whole-dataset node (index, pretrain, ...)
#   scope "playset"/"listed" -> dict[log_id, Artefact] over the play-set snapshot's logs / the logs
#                   another input names in its meta "log_ids" (dags/nodes.py)
Inputs = Mapping[str, Any]


@dataclass(frozen=True)
class TaskContext:
    """How one task runs, as opposed to what it computes: nothing here enters the run key or the
    output. The runner sets it per task (``TaskSpec``); a stage declared ``takes_context=True``
    receives it as ``run(params, inputs, ctx)``."""

    # draw step bars on stderr in long loops (training): the run asked for progress ([run] progress),
    # stderr is a terminal, and the task runs in the runner's own process (pool workers run side by side)
    progress: bool = False


@dataclass(frozen=True)
class Stage:
    name: str
    version: int
    params: type  # a frozen dataclass; ``params()`` gives the defaults
    output: Schema | str  # the layout it returns (a constant of schemas/layouts.py, or its name)
    run: Callable[[Any, Inputs], Artefact]
    doc: str = ""
    # Worker resources the task needs, e.g. {"GPU": 1} (honoured by the Dask executor).
    resources: Mapping[str, float] = field(default_factory=dict)
    takes_context: bool = False  # True: ``run(params, inputs, ctx)`` also receives the task's TaskContext

    @property
    def schema(self) -> Schema:
        """The declared output layout; the runner checks every artefact against it before storing."""
        if isinstance(self.output, Schema):
            return self.output
        if self.output not in SCHEMAS:
            from pipeline.errors import StageError

            raise StageError(f"stage {self.name!r} declares output {self.output!r}, which is not a layout in "
                             f"schemas/layouts.py ({', '.join(sorted(SCHEMAS))}). Fix: pass a Schema constant")
        return SCHEMAS[self.output]

    def call(self, params: Any, inputs: Inputs, ctx: TaskContext | None = None) -> Artefact:
        """Run the stage, handing it ``ctx`` if it takes one."""
        if self.takes_context:
            return self.run(params, inputs, ctx or TaskContext())
        return self.run(params, inputs)

    def default_params(self) -> Any:
        return self.params()

    def param_names(self) -> list[str]:
        return [f.name for f in dataclasses.fields(self.params)]


STAGES: Registry[Stage] = Registry("stage")
