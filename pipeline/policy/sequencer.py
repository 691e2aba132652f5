"""The subtask sequencer: which of a long-horizon demo's sub-trajectories the robot is doing now,
from what it observes alone (issue 27). Torch-free, so the deployed runtime can run it too.

A multi-step hand demo gives one goal cue per sub-trajectory (stage ``goal_vote`` with
``sequence`` set: each sub-trajectory votes its own colour from its own retrieved windows). At run
time the cue starts on the first and moves on when the sequencer says the current subtask is over.
The sim's subtask detectors never feed it: they score, after the policy acted.

``SEQUENCERS`` lists the rules:
- "none": one cue, the first sub-trajectory's, for the whole episode (goal v3, every stored run);
- "pause": play's operator pauses 2-4 steps between primitives and moves throughout one (the
  arm's joint speed is exactly 0 from a pause's second frame, and under 0.1 rad/s in 5% of a
  primitive's frames; ``sim/play.py``), and a policy trained on play does the same, when it is sure. The subtask is
  over when, at least ``min_steps`` after it began, the arm's joint speed stays under
  ``still_speed_rad_s`` for ``still_steps`` consecutive steps. It reads ``joint_vel_rad_s`` only.
- "moved": the pause rule, counted only once the active subtask's object has moved. A policy that
  hesitates stops dead before it has done anything (on dev cook seeds the pause rule moved on before
  the slide was done in 28 of 30 trials, docs/findings/cook.md section 4); every subtask that cook
  switches out of moves its object (the pot, the carrot, the lid). The object is the subtask's cue
  colour, the piece nearest where the cue was located when the subtask began, in the goal camera's
  frame; it has moved once that piece's centroid lies ``moved_frac`` image widths from where it was.
  Until a piece of the colour is in view (``locate.MIN_PIECE_PX`` pixels or more: a sliver is an
  edge, not an object), nothing can be watched, and the pause rule decides alone. It reads ``joint_vel_rad_s`` and ``frames[camera]``.

Units: steps at the control rate (5 Hz); joint speed = the norm of the arm joints' velocities (the
first ``arm_joints`` entries of ``joint_vel_rad_s``; the fingers excluded), rad/s.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Mapping

import numpy as np

from pipeline.config import check
from pipeline.policy.locate import MIN_PIECE_PX, colour_centroid, colour_piece, jpeg_round_trip

SEQUENCERS = ("none", "pause", "moved")


@dataclass(frozen=True)
class PauseRule:
    """When "pause" moves on (module doc). The defaults are chosen on play logs, where the operator's
    pauses mark every primitive's end (experiments/calibrate_sequencer.py: on 40 kitchen play logs
    they fire in 189 of 189 pauses and inside 0 of 229 primitives)."""

    still_speed_rad_s: float = 0.02  # the arm counts as still under this joint speed
    still_steps: int = 2  # consecutive still steps that end a subtask
    min_steps: int = 5  # a subtask lasts at least this many steps
    arm_joints: int = 6  # joint_vel_rad_s entries of the arm (the rest are fingers)

    def __post_init__(self):
        check(self.still_speed_rad_s > 0, f"still_speed_rad_s must be > 0, got {self.still_speed_rad_s}")
        check(self.still_steps >= 1, f"still_steps must be >= 1, got {self.still_steps}")
        check(self.min_steps >= 0, f"min_steps must be >= 0, got {self.min_steps}")
        check(self.arm_joints >= 1, f"arm_joints must be >= 1, got {self.arm_joints}")


class PauseSequencer:
    """``step(obs)`` once per control step with the step's observation (``observation.observation``)
    -> the active subtask index in [0, n). ``switched_at``: the step at which each move happened."""

    def __init__(self, n_subtasks: int, rule: PauseRule = PauseRule()):
        check(n_subtasks >= 1, f"a sequencer needs >= 1 subtask, got {n_subtasks}")
        self.n, self.rule = int(n_subtasks), rule
        self.reset()

    def reset(self) -> None:
        self.k, self.t, self.since, self.still = 0, 0, 0, 0
        self.switched_at: list[int] = []
        self.speed = 0.0  # the last step's arm joint speed, rad/s (the switch signal, for the journey)

    def step(self, obs: Mapping[str, Any]) -> int:
        if "joint_vel_rad_s" not in obs:
            from pipeline.errors import StageError

            raise StageError("the pause sequencer reads the arm's joint velocities, and the observation has no "
                             "'joint_vel_rad_s'. Fix: give the env's joint velocity sensor, or [stages.goal_vote] "
                             "sequence = \"none\"")
        r = self.rule
        self.t += 1
        self.since += 1
        self.speed = float(np.linalg.norm(np.asarray(obs["joint_vel_rad_s"], np.float64)[:r.arm_joints]))
        self.still = self.still + 1 if self.speed < r.still_speed_rad_s else 0
        ready = self._watch(obs)
        if self.k < self.n - 1 and self.since >= r.min_steps and self.still >= r.still_steps and ready:
            self.k += 1
            self.since, self.still = 0, 0
            self.switched_at.append(self.t)
            self._begin()
        return self.k

    def _watch(self, obs: Mapping[str, Any]) -> bool:
        """Whether the subtask may end at this step, besides the pause (always, for "pause")."""
        return True

    def _begin(self) -> None:
        """A new subtask began (after a move on)."""


class MovedSequencer(PauseSequencer):
    """"moved" (module doc): ``subgoals`` [{colour_bin, anchor?}] as goal_vote's meta, located in
    ``frames[camera]`` (after a JPEG round trip at ``jpeg_quality``, as the cue is). ``shift``: the
    active object's largest move so far, image widths (the journey's switch signal beside the speed)."""

    def __init__(self, n_subtasks: int, rule: PauseRule, subgoals, camera: str, moved_frac: float,
                 jpeg_quality: int = 0, min_piece_px: int = MIN_PIECE_PX):
        check(moved_frac > 0, f"moved_frac must be > 0, got {moved_frac}")
        check(min_piece_px >= 1, f"min_piece_px must be >= 1, got {min_piece_px}")
        self.min_piece_px = int(min_piece_px)
        check(len(subgoals) >= n_subtasks, f"the moved sequencer needs a subgoal per subtask: {len(subgoals)} "
                                           f"for {n_subtasks}")
        self.subgoals, self.camera = list(subgoals), str(camera)
        self.moved_frac, self.jpeg_quality = float(moved_frac), int(jpeg_quality)
        super().__init__(n_subtasks, rule)

    def reset(self) -> None:
        super().reset()
        self._begin()

    def _begin(self) -> None:
        self.start: np.ndarray | None = None  # (2,) (x, y) / size: the object where the subtask began
        self.watching = False  # a piece of the colour (MIN_PIECE_PX or more) is in view: start is where it was
        self.shift = 0.0

    def _watch(self, obs: Mapping[str, Any]) -> bool:
        frames = obs.get("frames") or {}
        if self.camera not in frames:
            from pipeline.errors import StageError

            raise StageError(f"the moved sequencer watches camera {self.camera!r}, and the observation's frames "
                             f"hold {sorted(frames)}. Fix: give that camera's frame each step, or [stages.goal_vote] "
                             "sequence = \"pause\"")
        frame = jpeg_round_trip(np.asarray(frames[self.camera]), self.jpeg_quality)
        sub = self.subgoals[self.k]
        if not self.watching:  # the subtask's first step (or the colour was not in view yet): where its object is
            near = sub.get("anchor")
            start, area = colour_piece(frame, int(sub["colour_bin"]), None if near is None else np.asarray(near, np.float32))
            self.watching = area >= self.min_piece_px  # a sliver (an edge, a highlight) is not an object to watch
            self.start = start if self.watching else None
            return not self.watching  # nothing to watch yet: the pause rule alone
        now = colour_centroid(frame, int(sub["colour_bin"]), self.start)
        if now is not None:
            self.shift = max(self.shift, float(np.hypot(*(now - self.start))))
        return self.shift >= self.moved_frac


def make_sequencer(spec: Mapping[str, Any] | None, n_subtasks: int, subgoals=(), camera: str = "external",
                   jpeg_quality: int = 0) -> PauseSequencer | None:
    """A goal artefact's ``sequencer`` meta ({"kind": ..., rule fields}) -> the sequencer, or None for
    "none" / no spec (one cue throughout). "moved" also needs the cue's ``subgoals``, its ``camera`` and
    ``jpeg_quality`` (``goal.Cue.new_sequencer`` passes them)."""
    if not spec or spec.get("kind", "none") == "none":
        return None
    kind = spec["kind"]
    if kind not in SEQUENCERS:
        from pipeline.errors import StageError

        raise StageError(f"goal cue: sequencer {kind!r} is not one of {SEQUENCERS}. Fix: set [stages.goal_vote] "
                         "sequence to one of them and re-run goal_vote")
    rule = PauseRule(**{k: v for k, v in spec.items() if k in PauseRule.__dataclass_fields__})
    if kind == "moved":
        return MovedSequencer(n_subtasks, rule, subgoals, camera, float(spec["moved_frac"]), jpeg_quality,
                              int(spec.get("min_piece_px", MIN_PIECE_PX)))
    return PauseSequencer(n_subtasks, rule)


def sequencer_spec(kind: str, rule: PauseRule, moved_frac: float | None = None) -> dict[str, Any]:
    """What a goal artefact records of its sequencer (``make_sequencer`` reads it back)."""
    if kind == "none":
        return {"kind": "none"}
    return {"kind": kind, **asdict(rule),
            **({"moved_frac": float(moved_frac), "min_piece_px": MIN_PIECE_PX} if kind == "moved" else {})}
