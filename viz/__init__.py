"""Rerun recordings of what each stage did. This package is the only place that imports rerun.

Each stage may register a recorder: ``@RECORDERS.register("track") def rec(rr, stream, params,
inputs, output)``. ``record(...)`` builds one ``.rrd`` (bytes) per (log, stage) with the
recorder's default blueprint; the runner stores it next to the artefact. Recorder modules live
in ``viz/<stage>.py`` and are imported on first use.
"""
from __future__ import annotations

import importlib
import os
import tempfile
from typing import Any, Callable

from pipeline.registry import Registry

RERUN_MINOR = "0.41"  # pinned in pyproject.toml; recordings are readable by this viewer minor
RECORDERS: Registry[Callable[..., Any]] = Registry("recorder")


def _recorder(stage: str) -> Callable[..., Any] | None:
    if stage not in RECORDERS:
        try:
            importlib.import_module(f"viz.{stage}")
        except ModuleNotFoundError as e:
            if e.name != f"viz.{stage}":
                raise
            return None
    return RECORDERS.get(stage) if stage in RECORDERS else None


def record(stage: str, params: Any, inputs: dict[str, Any], output: Any, title: str = "") -> bytes | None:
    """Return the .rrd bytes of ``stage``'s recording, or None if it has no recorder."""
    fn = _recorder(stage)
    if fn is None:
        return None
    import rerun as rr

    rec = rr.RecordingStream(application_id=f"hand_{stage}", recording_id=f"{stage}/{title}")
    with tempfile.TemporaryDirectory() as d:
        path = os.path.join(d, "rec.rrd")
        rec.save(path)  # file sink first, then log into it
        blueprint = fn(rr, rec, params, inputs, output)
        if blueprint is not None:
            rec.send_blueprint(blueprint, make_active=True, make_default=True)
        rec.flush()
        del rec
        with open(path, "rb") as f:
            return f.read()
