"""groundtruth: every ``/sim/<name>`` topic of a raw log -> ``groundtruth`` array ``<name>``.

Simulator ground truth is for scoring only; no method stage may take it as input (only the
oracle retrieval and the reports do). Each topic's (N, D) rows are taken at the sample nearest
each frame time of the tracking camera, giving float32 (T, D) (NaN passes through: it may mean
"not defined"). Labels and scene come from the
``sim`` metadata record. A log without ``/sim/`` topics (a real lab log) gives an empty
groundtruth artefact, not an error.
"""
from __future__ import annotations

import json
from dataclasses import dataclass, field
from typing import Literal

import numpy as np

from pipeline.config import check
from pipeline.errors import LogError
from pipeline.stage import STAGES, RawLog, Stage
from schemas.artefact import Artefact
from schemas.layouts import GROUNDTRUTH
from schemas.contract import CAMERAS, SIM_METADATA_NAME, SIM_PREFIX


@dataclass(frozen=True)
class GroundtruthParams:
    camera: str = CAMERAS[0]  # whose frame times the ground truth is aligned to (ingest's first camera)
    topics: dict[str, str] = field(default_factory=dict)  # same role -> topic remapping as ingest
    time_source: Literal["log", "header"] = "log"

    def __post_init__(self):
        check(bool(self.camera), "camera must be a camera name, got ''")


def _sim_meta(path: str, meta: dict[str, dict[str, str]]) -> dict:
    rec = meta.get(SIM_METADATA_NAME, {})
    out = {}
    for key, default in (("labels", []), ("scene", {})):
        try:
            out[key] = json.loads(rec[key]) if key in rec else default
        except json.JSONDecodeError as e:
            raise LogError(path, f"metadata sim.{key} is not JSON ({e})", expected="a JSON string",
                           fix="rewrite the sim metadata record") from None
    return out


def run(p: GroundtruthParams, inputs) -> Artefact:
    from pipeline.logs import extract as x
    from pipeline.logs.readers import open_log

    raw: RawLog = inputs["raw"]
    with open_log(raw.path) as src:
        sim_topics = sorted(t for t in src.topics() if t.startswith(SIM_PREFIX))
        if not sim_topics:
            return GROUNDTRUTH.artefact({},
                            {"labels": [], "scene": {}, "names": [], "log_id": raw.log_id, "camera": p.camera})
        cam = x.resolve_topic(src, f"camera.{p.camera}", p.topics)
        clock = x.TimeTrack(raw.path, cam, p.time_source)  # frame times; images are not decoded
        sims = [x.VectorTrack(raw.path, t, "log", "ground-truth", allow_nonfinite=True) for t in sim_topics]
        x.consume(src, [clock, *sims])  # one pass over the file
        t_ns = clock.finish()  # (T,)
        arrays: dict[str, np.ndarray] = {"t_ns": t_ns}
        for topic, tr in zip(sim_topics, sims):
            t, rows, _, _ = tr.finish()
            arrays[topic[len(SIM_PREFIX):]] = rows[x.nearest_index(t, t_ns)].astype(np.float32)  # (T, D)
        meta = _sim_meta(str(raw.path), src.metadata())
    names = sorted(k for k in arrays if k != "t_ns")
    meta.update(names=names, log_id=raw.log_id, camera=p.camera)
    return GROUNDTRUTH.artefact(arrays, meta)


STAGE = STAGES.add(Stage("groundtruth", 1, GroundtruthParams, GROUNDTRUTH, run,
                         doc="/sim/ topics -> ground truth aligned to camera frames (scoring only)"))
