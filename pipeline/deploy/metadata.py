"""The metadata an exported policy carries (``hand.*`` metadata_props, JSON values; pipeline/export/onnx.py
writes them), read and checked without torch. Format 1 files (no ``hand.format``) lack ``hand.execution``
and ``hand.camera_px``: they run with the evaluate stage's default execution, frames as given."""
from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any, Mapping

from pipeline.errors import DeployError
from pipeline.policy.control import EXECUTION_DEFAULTS, EXECUTIONS, proprio_dims
from pipeline.policy.goal import GOAL_KEY

FORMAT_VERSION = 2  # hand.format: bump when the metadata's meaning changes
REEXPORT = "re-export it with `hand export onnx DEMO --out FILE`"


@dataclass(frozen=True)
class Metadata:
    format: int
    cameras: tuple[str, ...]  # V views, in the graph's order
    image_size: int  # S: each view is area-resized to S x S px
    chunk: int  # K actions per query
    action_dim: int  # A
    proprio_keys: tuple[str, ...]  # concatenated in this order into the (J,) proprio input
    proprio_dims: tuple[int, ...]  # each key's width
    execution: dict[str, Any]  # control.Ensembler's arguments but the chunk
    camera_px: int | None  # frames are first area-resized to this square size (the evaluation's render size)
    goal: dict[str, Any] | None  # {camera, colour_bin, anchor?, missing?}: where target_px is located; None without the cue
    task: str | None
    method: str | None

    @property
    def reads_goal(self) -> bool:
        return GOAL_KEY in self.proprio_keys

    def width(self, key: str) -> int:
        return self.proprio_dims[self.proprio_keys.index(key)]


def _json(props: Mapping[str, str], key: str, path, required: bool = True):
    if key not in props:
        if required:
            raise DeployError(path, f"metadata {key!r}", "a HAND policy export (metadata hand.io, hand.policy_config)",
                              f"a file without it (keys: {sorted(props)[:8]})", fix=REEXPORT)
        return None
    try:
        return json.loads(props[key])
    except json.JSONDecodeError as e:
        raise DeployError(path, f"metadata {key!r}", "a JSON value", f"{props[key][:60]!r} ({e})", fix=REEXPORT) from None


def read_metadata(props: Mapping[str, str], path) -> Metadata:
    """An ONNX file's ``metadata_props`` (str -> str) -> ``Metadata``; a missing or unknown part is a DeployError."""
    fmt = int(_json(props, "hand.format", path, required=False) or 1)
    if fmt > FORMAT_VERSION:
        raise DeployError(path, "metadata 'hand.format'", f"format <= {FORMAT_VERSION} (this runtime)", str(fmt),
                          fix="update the runtime (pip install -U the project) to one that reads this format")
    io, cfg = _json(props, "hand.io", path), _json(props, "hand.policy_config", path)
    proprio = io["inputs"]["proprio"]
    keys = tuple(proprio["keys"])
    dims = tuple(proprio.get("dims") or proprio_dims(keys, int(proprio["shape"][1])))
    ex = {**EXECUTION_DEFAULTS, **(_json(props, "hand.execution", path, required=False) or {})}
    if ex["execution"] not in EXECUTIONS:
        raise DeployError(path, "metadata 'hand.execution'", f"execution one of {EXECUTIONS}", repr(ex["execution"]),
                          fix=REEXPORT)
    goal = _json(props, "hand.goal", path, required=False)
    meta = Metadata(format=fmt, cameras=tuple(io["inputs"]["frames"]["cameras"]), image_size=int(cfg["image_size"]),
                    chunk=int(cfg["chunk"]), action_dim=int(io["outputs"]["action"]["shape"][2]), proprio_keys=keys,
                    proprio_dims=dims, execution=ex, camera_px=_json(props, "hand.camera_px", path, required=False),
                    goal=goal, task=_json(props, "hand.task", path, required=False),
                    method=_json(props, "hand.method", path, required=False))
    if meta.reads_goal and (not goal or goal.get("colour_bin") is None):
        raise DeployError(path, "metadata 'hand.goal'", f"the colour to locate for proprio {GOAL_KEY!r} "
                          "(colour_bin, camera)", repr(goal),
                          fix="export from a demo whose goal vote found a colour (`hand export onnx`)")
    return meta
