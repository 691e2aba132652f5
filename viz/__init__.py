"""Rerun recordings of what each stage did. This package is the only place that imports rerun.

Each stage may register a recorder: ``@RECORDERS.register("track") def rec(rr, stream, params,
inputs, output)``. ``record(...)`` builds one ``.rrd`` (bytes) per (node, log) with the recorder's
default blueprint; the runner stores it next to the artefact. Recorder modules live in
``viz/<stage>.py`` and are imported on first use.

One journey per log: every per-log node writes into the same recording, application ``hand``,
recording id ``journey_id(log_id)`` (from the log's content id), so ``viz.journey`` can merge
them onto one ``frame`` timeline (see ``viz/journey.py``). The stream a recorder gets is
``Scoped``: a relative entity path lands under the node's root (``retrieve.strap/match/0``),
an absolute one (``/camera/external``) is shared by the journey, so the track drawn by ``track``
sits on the frames logged by ``ingest``.
"""
from __future__ import annotations

import importlib
import os
import tempfile
from typing import Any, Callable

from pipeline.registry import Registry

RERUN_MINOR = "0.41"  # pinned in pyproject.toml; recordings are readable by this viewer minor
JOURNEY_APP = "hand"  # application id of every per-log recording
RECORDERS: Registry[Callable[..., Any]] = Registry("recorder")


def journey_id(log_id: str) -> str:
    """The recording id every node of one log writes into (deterministic: the log's content id)."""
    return f"log-{log_id[:16]}"


class Scoped:
    """A RecordingStream whose relative entity paths live under ``root``; ``/x`` stays ``x``."""

    def __init__(self, stream, root: str):
        self.stream, self.root = stream, root.strip("/")

    def path(self, p: str) -> str:
        return p[1:] if p.startswith("/") else f"{self.root}/{p}" if p else self.root

    def log(self, p: str, *args, **kwargs):
        return self.stream.log(self.path(p), *args, **kwargs)

    def send_columns(self, p: str, *args, **kwargs):
        return self.stream.send_columns(self.path(p), *args, **kwargs)

    def __getattr__(self, name: str):  # set_time, flush, ... pass through
        return getattr(self.stream, name)


def _recorder(stage: str) -> Callable[..., Any] | None:
    if stage not in RECORDERS:
        try:
            importlib.import_module(f"viz.{stage}")
        except ModuleNotFoundError as e:
            if e.name != f"viz.{stage}":
                raise
            return None
    return RECORDERS.get(stage) if stage in RECORDERS else None


def record(stage: str, params: Any, inputs: dict[str, Any], output: Any, title: str = "",
           node: str | None = None, log_id: str | None = None) -> bytes | None:
    """Return the .rrd bytes of ``stage``'s recording for one (node, log), or None if it has no recorder.

    ``log_id``: the log's content id for per-log nodes (the recording joins that log's journey),
    None for whole-dataset nodes (a recording of their own).
    """
    fn = _recorder(stage)
    if fn is None:
        return None
    import rerun as rr

    node = node or stage
    # The SDK never frees a Python RecordingStream's batcher threads (rerun issue #2116), and by
    # default each wakes every 200 ms: a `make demo` worker that had written ~4000 recordings spent
    # ~40% of a core waking them. With automatic flushing off they sleep; ``flush()`` below still
    # writes everything (bench/bench_viz_threads.py).
    batcher = rr.ChunkBatcherConfig.NEVER()
    if log_id:
        rec = rr.RecordingStream(application_id=JOURNEY_APP, recording_id=journey_id(log_id), batcher_config=batcher)
    else:
        rec = rr.RecordingStream(application_id=f"hand_{stage}", recording_id=f"{node}/{title}", batcher_config=batcher)
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "rec.rrd")
        rec.save(path)  # file sink first, then log into it
        blueprint = fn(rr, Scoped(rec, node), params, inputs, output)
        if blueprint is not None:
            rec.send_blueprint(blueprint, make_active=True, make_default=True)
        rec.flush()
        del rec
        with open(path, "rb") as f:
            return f.read()
