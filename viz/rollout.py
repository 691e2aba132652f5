"""Rerun recording of one simulated rollout or log bundle (``sim.env.KitchenEnv.rollout_bundle()``,
``sim.play.play_episode``, ``sim.handdemo.hand_demo``): the camera frames with the ground-truth
tracked point, joint positions, actions and task labels over time.

    from viz.rollout import record_rollout
    record_rollout(env.rollout_bundle(), "rollout.rrd")
"""
from __future__ import annotations

from pathlib import Path

import numpy as np


def record_rollout(bundle, path: str | Path, title: str = "rollout") -> Path:
    import rerun as rr
    import rerun.blueprint as rrb

    path = Path(path)
    rec = rr.RecordingStream(application_id="hand/sim", recording_id=title)
    rec.save(str(path))
    sim = bundle.sim
    labels = list(bundle.sim_labels)
    cams = list(bundle.frames)
    for t in range(len(bundle.t_ns)):
        rec.set_time("step", sequence=t)
        for cam in cams:
            rec.log(f"{cam}/image", rr.Image(bundle.frames[cam][t]))
            px, vis = sim.get(f"px/{cam}"), sim.get(f"visible/{cam}")
            if px is not None and (vis is None or vis[t, 0] > 0):
                rec.log(f"{cam}/image/point", rr.Points2D(px[t:t + 1], radii=1.5, colors=[[0, 255, 255]]))
        if bundle.joint_pos_rad is not None:
            for j, name in enumerate(bundle.joint_names):
                rec.log(f"joints/{name}", rr.Scalars(float(bundle.joint_pos_rad[t, j])))
        if bundle.action is not None:
            for j in range(bundle.action.shape[1]):
                name = bundle.action_names[j] if j < len(bundle.action_names) else f"a{j}"
                rec.log(f"action/{name}", rr.Scalars(float(bundle.action[t, j])))
        if "task_id" in sim:
            k = int(sim["task_id"][t, 0])
            rec.log("task", rr.TextLog(labels[k] if 0 <= k < len(labels) else "(pause)"))
    if "success" in bundle.extra:
        rec.log("success", rr.TextDocument(str(bundle.extra["success"])), static=True)
    views = [rrb.Spatial2DView(origin=f"{c}/image") for c in cams]
    plots = [rrb.TimeSeriesView(origin="joints")] + ([rrb.TimeSeriesView(origin="action")]
                                                     if bundle.action is not None else [])
    rec.send_blueprint(rrb.Blueprint(rrb.Horizontal(rrb.Vertical(*views), rrb.Vertical(*plots, rrb.TextLogView(origin="task")))),
                       make_active=True, make_default=True)
    rec.flush()
    del rec
    return path


_ = np  # arrays arrive as numpy
