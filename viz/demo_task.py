"""Rerun recording of demo_task: the task and subtask count that base and blind are evaluated on.

One text panel in the demo's journey, so a reader of that demo sees what the demo-free methods
were told (and that they saw nothing else of it).
"""
from __future__ import annotations

from viz import RECORDERS


@RECORDERS.register("demo_task")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    m = output.meta
    n = "not given" if m.get("n_subtasks") is None else m["n_subtasks"]
    text = (f"# demo_task\n\ntask: **{m['task']}**, subtasks: {n}\n\nThe base policy and the blind baseline are "
            "evaluated on this alone, so every demo of this task shares their rollouts.")
    stream.log("summary", rr.TextDocument(text, media_type=rr.MediaType.MARKDOWN), static=True)
    return rrb.Blueprint(rrb.TextDocumentView(origin=stream.path("summary"), name="demo task"))
