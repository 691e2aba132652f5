"""demo_task: what a hand demo asks for -- its task name, subtask count and world -- and nothing else.

``base`` and ``blind`` never look at the demo; they only need to know which task to roll out. They
are evaluated on this artefact instead of the demo's episode. Every demo of one task gives the same
bytes, so their evaluations share one run key and run once per task (and per trial-seed replica),
not once per demo; the report counts each of those rollouts once.
"""
from __future__ import annotations

from dataclasses import dataclass

from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import DEMO_TASK, EPISODE


@dataclass(frozen=True)
class DemoTaskParams:
    pass


def run(p: DemoTaskParams, inputs) -> Artefact:
    ep = inputs["episode"].require(EPISODE.name)
    task = ep.meta.get("task")
    if not task:
        raise StageError(f"demo_task: hand demo {str(ep.meta.get('log_id'))[:12]} has no task in its metadata "
                         "(MCAP metadata 'hand_demo' key 'task'). Fix: record the demo with its task name, "
                         "or pass `hand adapt --task NAME`")
    n = ep.meta.get("n_subtasks")
    world = {"world": str(ep.meta["world"])} if ep.meta.get("world") else {}  # where to evaluate; none = the kitchen
    return DEMO_TASK.artefact({}, {"task": str(task), "n_subtasks": None if n is None else int(n), **world})


STAGE = STAGES.add(Stage("demo_task", 1, DemoTaskParams, DEMO_TASK, run,
                         doc="a hand demo's task name and subtask count, without its frames"))
