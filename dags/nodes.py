"""Graph vocabulary: a Node is a stage placed in the graph, with its inputs and partitioning."""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal

# One task per ...:  every log | play logs | hand logs (demo + probe) | demo logs | once
Per = Literal["log", "play", "hand", "demo", "dataset"]
# What an input delivers: the same log's artefact | a dict over logs of a role | one artefact |
# a dict over the play logs of the current play-set snapshot (pipeline/playset.py) | a dict over
# the logs that another input of this node names in its meta "log_ids" (``In.by``)
Scope = Literal["same", "play", "hand", "demo", "all", "one", "playset", "listed"]

# Log roles, from the dataset config: play logs, hand demos used for policies ("demo"), and
# hand demos used only to probe retrieval robustness ("probe": camera shifts, OOD scenes).
ROLES = ("play", "demo", "probe")
PER_ROLES: dict[str, tuple[str, ...]] = {
    "log": ROLES,
    "play": ("play",),
    "hand": ("demo", "probe"),
    "demo": ("demo",),
    "all": ROLES,
}


@dataclass(frozen=True)
class In:
    name: str  # keyword the stage's run() receives
    node: str  # upstream node name, or "raw" for the raw log itself
    scope: Scope = "same"
    by: str = ""  # scope "listed": the name of the input (earlier in the node) whose meta "log_ids" list the logs
    load: bool = True  # False: the stage receives the object ids (content addresses), not the artefacts


@dataclass(frozen=True)
class Node:
    name: str  # unique in the graph, e.g. "retrieve.strap"
    stage: str  # stage name in pipeline.stage.STAGES
    module: str  # module that registers the stage
    per: Per
    inputs: tuple[In, ...]
    params: dict[str, Any] = field(default_factory=dict)  # variant overrides on top of config
    doc: str = ""
