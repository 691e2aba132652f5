"""Rerun recording of goal: a play log's frames with its goal cue (where the policy is told to go) and
the tracked point on the frame timeline; a hand demo's colour bin, the one evaluation looks for."""
from __future__ import annotations

import numpy as np

from viz import RECORDERS


@RECORDERS.register("goal")
def record(rr, stream, params, inputs, output):
    import rerun.blueprint as rrb

    from pipeline.policy.goal import GOAL_KEY
    from pipeline.stages._frames import frames_of

    if output.meta.get("kind") == "hand":
        stream.log("summary", rr.TextDocument(
            f"hand demo: evaluation locates colour bin {output.meta.get('colour_bin')} (objects.colour_bins) in "
            f"the robot's {output.meta.get('camera')} view, in each episode's first frame"), static=True)
        return rrb.Blueprint(rrb.TextDocumentView(origin=stream.path("summary")), collapse_panels=False)
    _, frames = frames_of(inputs["episode"], output.meta.get("camera") or "")
    size = frames.shape[2]
    goal = output.arrays[GOAL_KEY] * size  # (T, 2) px
    track = np.asarray(inputs["track"].arrays["xy_px"], np.float32)  # (T, 2) px
    for t in range(len(frames)):
        stream.set_time("frame", sequence=t)
        stream.log("frame", rr.Image(frames[t]))
        stream.log("frame/goal", rr.Points2D([goal[t]], radii=[2.0], colors=[[255, 0, 255]], labels=["goal"]))
        stream.log("frame/tracked", rr.Points2D([track[t]], radii=[1.0], colors=[[255, 255, 255]]))
    stream.log("summary", rr.TextDocument(
        "play log: the goal cue (magenta) is, over each sub-trajectory, where the colour its tip touched lies in "
        "its first frame; elsewhere the tracked point (white)"), static=True)
    return rrb.Blueprint(rrb.Vertical(rrb.Spatial2DView(origin=stream.path("frame"), name="goal cue"),
                                      rrb.TextDocumentView(origin=stream.path("summary"))),
                         rrb.TimePanel(timeline="frame"), collapse_panels=False)
