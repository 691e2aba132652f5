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

Units: steps at the control rate (5 Hz); joint speed = the norm of the arm joints' velocities (the
first ``arm_joints`` entries of ``joint_vel_rad_s``; the fingers excluded), rad/s.
"""
from __future__ import annotations

from dataclasses import asdict, dataclass
from typing import Any, Mapping

import numpy as np

from pipeline.config import check

SEQUENCERS = ("none", "pause")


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
        if self.k < self.n - 1 and self.since >= r.min_steps and self.still >= r.still_steps:
            self.k += 1
            self.since, self.still = 0, 0
            self.switched_at.append(self.t)
        return self.k


def make_sequencer(spec: Mapping[str, Any] | None, n_subtasks: int) -> PauseSequencer | None:
    """A goal artefact's ``sequencer`` meta ({"kind": ..., rule fields}) -> the sequencer, or None for
    "none" / no spec (one cue throughout)."""
    if not spec or spec.get("kind", "none") == "none":
        return None
    kind = spec["kind"]
    if kind not in SEQUENCERS:
        from pipeline.errors import StageError

        raise StageError(f"goal cue: sequencer {kind!r} is not one of {SEQUENCERS}. Fix: set [stages.goal_vote] "
                         "sequence to one of them and re-run goal_vote")
    rule = PauseRule(**{k: v for k, v in spec.items() if k != "kind"})
    return PauseSequencer(n_subtasks, rule)


def sequencer_spec(kind: str, rule: PauseRule) -> dict[str, Any]:
    """What a goal artefact records of its sequencer (``make_sequencer`` reads it back)."""
    return {"kind": kind, **asdict(rule)} if kind != "none" else {"kind": "none"}
