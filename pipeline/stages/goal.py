"""goal: per log, the goal cue a base policy reads: where the touched colour is (play), which colour (hand).

Play log: ``target_px`` (T, 2), at every frame of a sub-trajectory the centroid, in its first frame,
of the colour its effector's tip touched (stage ``touch``), else of its wide window's strongest
colour -- with ``cue = "piece"`` only of that colour's piece nearest the tip point -- else the tip
point at contact; outside every sub-trajectory the tracked point (``between = "next"``: before each
sub-trajectory, its cue; issue 27; ``place = "release"``: a pick-and-place's frames from the grasp on
point where the gripper opened, read from the logged gripper command). Hand demo: the colour bin to
locate in the robot's view at evaluation (``colour_bin``) and, for "piece", the tip point it was
touched at (``anchor``). Images, tracks, touch features and the logged gripper command only: no ground truth.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import StageError
from pipeline.config import check
from pipeline.policy.goal import (BETWEEN, COLOURS, CUES, GOAL_KEY, PLACES, demo_colour, play_goal,
                                  tip_points, touch_left)
from pipeline.retrieval.index import paths_arrays
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of
from schemas.artefact import Artefact
from schemas.layouts import GOAL


@dataclass(frozen=True)
class GoalParams:
    # dev seeds: docs/findings/close.md (white is the microwave's body and the stove's knob). The
    # window, tip offset and tip weight are the touch stage's
    cue: str = "piece"  # where a colour is: "piece", its connected piece nearest the tip; "centroid", all its pixels (v2)
    # which colour: "tip", the one at the effector's tip; "left", the one that left the tip point between the
    # sub-trajectory's first and last frame (the pushed or taken object), else the tip's (pipeline/policy/goal.py)
    colour: str = "tip"
    # (pipeline/policy/goal.py BETWEEN)
    between: str = "track"  # play's pause frames: "track", the tracked point; "next", the next sub-trajectory's cue
    # (pipeline/policy/goal.py PLACES)
    place: str = "none"  # a pick-and-place's carry frames: "none", the picked object's cue; "release", where it was put
    gripper_dim: int = -1  # the action channel that commands the gripper (> 0 closes), as the ensembler reads it (policy/control.py)

    def __post_init__(self):
        check(self.cue in CUES, f"cue must be one of {CUES}, got {self.cue!r}")
        check(self.between in BETWEEN, f"between must be one of {BETWEEN}, got {self.between!r}")
        check(self.colour in COLOURS, f"colour must be one of {COLOURS}, got {self.colour!r}")
        check(self.place in PLACES, f"place must be one of {PLACES}, got {self.place!r}")


def run(p: GoalParams, inputs) -> Artefact:
    touch, tr = inputs["touch"].require("touch"), inputs["track"].require("track")
    _, _, bounds = paths_arrays(inputs["paths"].require("paths"), "goal")
    hist, weight, kind = np.asarray(touch.arrays["hist"], np.float32), float(touch.meta["tip_weight"]), touch.meta.get("kind")
    camera = touch.meta.get("camera") or ""
    if len(hist) != len(bounds):
        raise StageError(f"goal: the touch artefact has {len(hist)} sub-trajectories, the paths {len(bounds)}. "
                         "Fix: re-run touch on this log")
    meta = {"goal": "touch_colour", "kind": kind, "camera": camera, "cue": p.cue,
            **({"colour": p.colour} if p.colour != "tip" else {}),
            **({"between": p.between} if p.between != "track" and kind != "hand" else {}),
            **({"place": p.place, "gripper_dim": p.gripper_dim} if p.place != "none" and kind != "hand" else {})}
    left = touch_left(touch, p.colour)
    _, frames = frames_of(inputs["episode"], camera)
    if kind == "hand":
        if not len(hist):
            raise StageError("goal: the hand demo has no sub-trajectory to read a touched colour from. "
                             "Fix: check its track and segments (`hand view` the demo)")
        colour, s = demo_colour(hist, weight, left)
        meta["colour_bin"] = colour
        if p.cue == "piece":
            tip = tip_points(touch.arrays["xy_px"], tuple(touch.meta["tip_offset_px"]), frames.shape[2])[s]
            meta["anchor"] = [round(float(v), 6) for v in tip]
        return GOAL.artefact({}, meta)
    xy = np.asarray(tr.arrays["xy_px"], np.float32)
    if len(xy) != len(frames):
        raise StageError(f"goal: the track has {len(xy)} points, the episode {len(frames)} frames. "
                         "Fix: re-run track on this episode")
    grip = gripper_command(inputs["episode"], p.gripper_dim) if p.place != "none" else None  # (T,) read only for place
    target = play_goal(frames, xy, bounds, hist, touch.arrays["xy_px"], tuple(touch.meta["tip_offset_px"]), weight,
                       p.cue, left, p.between, grip, p.place)
    return GOAL.artefact({GOAL_KEY: target}, meta)


def gripper_command(ep: Artefact, dim: int) -> np.ndarray:
    """A play episode's (T,) gripper command (> 0 closes): action channel ``dim``."""
    act = np.asarray(ep.arrays.get("action", np.zeros((0, 0))), np.float32)
    if act.ndim != 2 or not -act.shape[1] <= dim < act.shape[1]:
        raise StageError(f"goal: place = \"release\" reads the gripper command from action channel {dim}, and "
                         f"this episode's action is {act.shape}. Fix: set [stages.goal] gripper_dim to the "
                         "gripper's channel, or place = \"none\"")
    return act[:, dim]


STAGE = STAGES.add(Stage("goal", 3, GoalParams, GOAL, run, doc=__doc__.splitlines()[0]))
