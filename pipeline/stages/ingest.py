"""ingest: a raw log (MCAP, ROS 1 bag, ROS 2 bag) -> an ``episode`` artefact (schemas/layouts.py).

Play log: per-camera frames resized to ``width`` x ``height``, the first camera's frame times
``t_ns``, joint positions/velocities linearly interpolated at those times, and the action in
force at each frame (the last one sent at or before it). Hand log: frames and ``t_ns`` only,
plus the task metadata (and the world, for a simulated demo outside the kitchen: evaluation rolls
out there). Topics under ``/sim/`` and the ``sim`` metadata record are never read here.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pipeline.config import check
from pipeline.errors import LogError
from pipeline.stage import STAGES, RawLog, Stage
from schemas.artefact import Artefact
from schemas.layouts import EPISODE
from schemas.contract import CAMERAS, DEFAULT_TOPICS, DEMO_METADATA_NAME, SIM_PREFIX


@dataclass(frozen=True)
class IngestParams:
    width: int = 128  # px, every camera is resized to this (INTER_AREA)
    height: int = 128  # px
    # Cameras to read, by name; the first is the tracking camera and must be present, the others
    # are read when the log has them.
    cameras: tuple[str, ...] = CAMERAS
    # role -> topic, on top of schemas.contract.DEFAULT_TOPICS, e.g. {"joint_states": "/arm/joints"}.
    # A camera role without an entry uses /camera/<name>/image/compressed, else /camera/<name>/image_raw.
    topics: dict[str, str] = field(default_factory=dict)
    time_source: Literal["log", "header"] = "log"  # message log time, or the header stamp
    # Hand demos only: override the log's own task / subtask count (`hand adapt --task --subtasks`)
    task: str | None = None
    n_subtasks: int | None = None

    def __post_init__(self):
        check(8 <= self.width <= 4096, f"width must be in [8, 4096] px, got {self.width}")
        check(8 <= self.height <= 4096, f"height must be in [8, 4096] px, got {self.height}")
        check(len(self.cameras) >= 1 and len(set(self.cameras)) == len(self.cameras),
              f"cameras must be one or more distinct names, got {list(self.cameras)}")
        roles = {f"camera.{c}" for c in self.cameras} | set(DEFAULT_TOPICS)
        bad = sorted(set(self.topics) - roles)
        check(not bad, f"topics has unknown role(s) {bad}; roles: {sorted(roles)}")
        sim = sorted(t for t in self.topics.values() if t.startswith(SIM_PREFIX))
        check(not sim, f"topics {sim} are under {SIM_PREFIX}, reserved for simulator ground truth")
        check(self.task is None or bool(self.task.strip()), f"task must be a non-empty name, got {self.task!r}")
        check(self.n_subtasks is None or self.n_subtasks >= 1, f"n_subtasks must be >= 1, got {self.n_subtasks}")


def _demo_meta(path: str, meta: dict[str, dict[str, str]]) -> tuple[str | None, int | None, str | None]:
    """The demo record's task, subtask count and world (a simulated demo outside the kitchen says which)."""
    demo = meta.get(DEMO_METADATA_NAME, {})
    n = demo.get("n_subtasks")
    if n is not None:
        try:
            n = int(n)
            if n < 1:
                raise ValueError
        except ValueError:
            raise LogError(path, f"metadata {DEMO_METADATA_NAME}.n_subtasks = {demo['n_subtasks']!r}",
                           expected="a positive integer", fix="fix the metadata record") from None
    return demo.get("task") or None, n, demo.get("world") or None


def run(p: IngestParams, inputs) -> Artefact:
    from pipeline.logs import extract as x
    from pipeline.logs.readers import open_log

    raw: RawLog = inputs["raw"]
    path = str(raw.path)
    with open_log(raw.path) as src:
        counts = src.message_counts()
        if counts is not None and sum(counts.values()) == 0:
            raise LogError(path, "empty log: no messages", expected="camera images (and joints/actions for play logs)",
                           fix="remove the file from the dataset folder or re-record it")
        size = (p.width, p.height)
        cams = [(c, x.resolve_topic(src, f"camera.{c}", p.topics, required=(i == 0))) for i, c in enumerate(p.cameras)]
        cams = [(c, t) for c, t in cams if t is not None]
        cam_tracks = [x.CameraTrack(raw.path, t, size, p.time_source, capacity=(counts or {}).get(t)) for _, t in cams]
        tracks: list = list(cam_tracks)
        if raw.kind == "play":
            jt = x.resolve_topic(src, "joint_states", p.topics)
            at = x.resolve_topic(src, "action", p.topics)
            joints = x.VectorTrack(raw.path, jt, p.time_source, "joint state")
            actions = x.VectorTrack(raw.path, at, p.time_source, "action")
            tracks += [joints, actions]
        x.consume(src, tracks)  # one pass over the file
        t_ns, first, src_wh = cam_tracks[0].finish()  # (T,), (T, H, W, 3): the frame clock
        arrays: dict[str, np.ndarray] = {f"frames/{cams[0][0]}": first, "t_ns": t_ns}
        source_px = {cams[0][0]: list(src_wh)}
        for (c, _), tr in zip(cams[1:], cam_tracks[1:]):
            t_c, fr, wh = tr.finish()
            arrays[f"frames/{c}"] = fr[x.nearest_index(t_c, t_ns)]  # (T, H, W, 3) nearest in time
            source_px[c] = list(wh)
        meta = {"joint_names": [], "action_names": [], "task": None, "n_subtasks": None}
        used = {f"camera.{c}": t for c, t in cams}
        if raw.kind == "play":
            tj, pos, vel, names = joints.finish()
            arrays["joint_pos_rad"] = x.interp_rows(tj, pos, t_ns).astype(np.float32)  # (T, J) rad
            if vel is None:  # velocity not recorded: differentiate the positions
                vel_t = np.gradient(arrays["joint_pos_rad"], (t_ns - t_ns[0]) / 1e9, axis=0) if len(t_ns) > 1 else \
                    np.zeros_like(arrays["joint_pos_rad"])
            else:
                vel_t = x.interp_rows(tj, vel, t_ns)
            arrays["joint_vel_rad_s"] = np.asarray(vel_t, np.float32)  # (T, J) rad/s
            ta, act, _, anames = actions.finish()
            arrays["action"] = x.hold_rows(ta, act, t_ns).astype(np.float32)  # (T, A) held
            meta["joint_names"] = names or [f"joint{j}" for j in range(pos.shape[1])]
            meta["action_names"] = anames or [f"a{j}" for j in range(act.shape[1])]
            used.update(joint_states=jt, action=at)
        else:
            meta["task"], meta["n_subtasks"], world = _demo_meta(path, src.metadata())
            if world:  # only then: a kitchen demo's episode is what it always was
                meta["world"] = world
            meta["task"] = p.task or meta["task"]
            meta["n_subtasks"] = p.n_subtasks or meta["n_subtasks"]
        fmt = src.format
    T = len(t_ns)
    fps = (T - 1) / ((t_ns[-1] - t_ns[0]) / 1e9) if T > 1 else 0.0
    meta.update(log_id=raw.log_id, kind=raw.kind, cameras=[c for c, _ in cams], width=p.width, height=p.height,
                fps=round(float(fps), 6), source_format=fmt, source_px=source_px, topics=used, n_frames=T)
    return EPISODE.artefact(arrays, meta)


STAGE = STAGES.add(Stage("ingest", 1, IngestParams, EPISODE, run,
                         doc="raw log -> episode: frames, joints and actions aligned to camera frames"))
