"""A recorded log through the runtime: the actions the policy would have sent at each of its frames.

The log is read as ingest reads a play log (pipeline/stages/ingest.py: the first policy camera's
frames are the clock, every view area-resized to the file's ``camera_px``, joints interpolated
at the frame times, the recorded action the one in force at each frame), so the policy sees
what it saw in training. One log is one episode: the runtime is reset on its first frame.
"""
from __future__ import annotations

from pathlib import Path
from typing import Callable

import numpy as np

from pipeline.deploy.runtime import Policy
from pipeline.errors import LogError

POLICY_TOPIC = "/policy/action"


def read_log(path: str | Path, policy: Policy, size_px: int | None = None):
    """-> the log as an ``episode`` artefact with the policy's cameras at ``size_px`` (default the file's
    ``camera_px``, else 128) square."""
    from pipeline.stage import RawLog
    from pipeline.stages.ingest import IngestParams
    from pipeline.stages.ingest import run as ingest

    px = int(size_px or policy.meta.camera_px or 128)
    ep = ingest(IngestParams(width=px, height=px, cameras=policy.cameras),
                {"raw": RawLog(Path(path), "replay", "play")})
    missing = [c for c in policy.cameras if f"frames/{c}" not in ep.arrays]
    if missing:
        raise LogError(str(path), f"no images for the policy's camera(s) {missing}",
                       topic=" or ".join(f"/camera/{c}/image/compressed" for c in missing),
                       expected=f"one image topic per policy camera {list(policy.cameras)}",
                       fix="record every camera the policy was trained on")
    return ep


def replay(policy: Policy, ep, progress: Callable[[int, int], None] | None = None) -> np.ndarray:
    """An episode artefact -> (T, A) float64: ``policy.act`` at every frame, reset on the first."""
    a = ep.arrays
    n = len(a["t_ns"])
    views = lambda i: {c: a[f"frames/{c}"][i] for c in policy.cameras}  # noqa: E731
    policy.reset(views(0))
    out = np.zeros((n, policy.meta.action_dim))
    for i in range(n):
        out[i] = policy.act(views(i), a["joint_pos_rad"][i], a["joint_vel_rad_s"][i])
        if progress is not None and (i % 10 == 9 or i == n - 1):
            progress(i + 1, n)
    return out
