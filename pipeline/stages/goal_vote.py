"""goal_vote: a hand demo's goal colour, read off the play sub-trajectories its retrieval returned.

The colour the robot touched in the retrieved windows of the demo's first sub-trajectory, each
window voting its sub-trajectory's tip colour (else its wide window's strongest bin) with its
retrieval weight (``pipeline/policy/goal.py`` ``vote_colour``); with the goal stage's cue "piece",
the mean of those windows' own play cues (``anchor``, which picks the colour's piece). The demo's own
colour (stage ``goal``) where nothing was retrieved. A method's policy is evaluated with its own retrieval's
vote; the base alone, which retrieves nothing, with the demo's own colour.

``missing``: where the cue points at evaluation when the voted colour is nowhere in the first frame
(``goal.locate_goal``): the image centre, the anchor, or ("next") the vote's runner-up colours in
order (meta ``runners_up``), the first in view, else the anchor. On the affordances world's dev seeds the
push-left vote is a shade the JPEG play frames give the button beside the block, which a clean
render does not hold (docs/findings/affordances.md), so the centre sent the policy away from it.
``cue_jpeg`` (a JPEG quality, 0 = off; meta ``cue_jpeg``): evaluation and the deployed runtime pass the
first frame through JPEG at that quality before locating the colour, as the play logs' frames went
([sim] jpeg_quality): a vote for a shade only compression makes is then found where play found it.

``sequence`` (issue 27, ``pipeline/policy/sequencer.py``): with "pause" or "moved", every sub-trajectory of the
demo also votes its own colour from its own retrieved windows (meta ``subgoals``, one per
sub-trajectory, the first being the cue above), and meta ``sequencer`` says when evaluation and the
deployed runtime move the cue to the next one. "none" (the default), and any demo of one
sub-trajectory, leave the artefact as it was.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, ClassVar

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.policy.goal import MISSING, vote_colour
from pipeline.policy.sequencer import SEQUENCERS, PauseRule, sequencer_spec
from pipeline.stage import STAGES, Stage
from schemas.artefact import Artefact
from schemas.layouts import GOAL


@dataclass(frozen=True)
class GoalVoteParams:
    missing: str = "centre"  # the voted colour not in view: "centre" (the image's), "anchor" or "next" (MISSING)
    cue_jpeg: int = 0  # JPEG quality the cue's frame goes through before the colour is located (0: none)
    sequence: str = "none"  # "pause": one cue per sub-trajectory, moved on when the arm pauses (SEQUENCERS)
    # the "pause" rule (pipeline/policy/sequencer.py PauseRule, whose defaults these are: chosen on play's
    # labels by experiments/calibrate_sequencer.py)
    still_speed_rad_s: float = PauseRule.still_speed_rad_s  # "pause": the arm counts as still under this joint speed
    still_steps: int = PauseRule.still_steps  # "pause": consecutive still steps that end a subtask
    min_steps: int = PauseRule.min_steps  # "pause": steps a subtask lasts at least
    moved_frac: float = 0.05  # "moved": the subtask's object must have moved this far (image widths) first

    # added after stores existed: at these values they leave every stored goal_vote key as it was
    # (pipeline/params.py; moved_frac acts only with sequence = "moved", which did not exist)
    KEY_NEUTRAL: ClassVar[dict[str, Any]] = {"cue_jpeg": 0, "moved_frac": 0.05}

    def __post_init__(self):
        check(self.missing in MISSING, f"missing must be one of {MISSING}, got {self.missing!r}")
        check(0 <= self.cue_jpeg <= 100, f"cue_jpeg must be a JPEG quality in [1, 100], or 0 (off), got {self.cue_jpeg}")
        check(self.sequence in SEQUENCERS, f"sequence must be one of {SEQUENCERS}, got {self.sequence!r}")
        check(0 < self.moved_frac < 1, f"moved_frac must be in (0, 1) image widths, got {self.moved_frac}")
        self.rule()  # its own checks

    def rule(self) -> PauseRule:
        return PauseRule(self.still_speed_rad_s, self.still_steps, self.min_steps)


def run(p: GoalVoteParams, inputs) -> Artefact:
    own = inputs["own"].require("goal")
    if own.meta.get("kind") != "hand":
        raise StageError("goal_vote: the log is not a hand demo (its goal artefact is a play log's). "
                         "Fix: list it under [dataset] demo")
    cue = own.meta.get("cue", "centroid")
    retrieved = inputs["retrieved"].require("retrieved")
    meta = {"goal": own.meta["goal"], "kind": "hand", "camera": own.meta["camera"], "cue": cue,
            **({"missing": p.missing} if p.missing != "centre" else {}),
            **({"cue_jpeg": int(p.cue_jpeg)} if p.cue_jpeg else {})}
    first = _vote(own, retrieved, inputs, cue, 0, p.missing == "next")
    n = len(retrieved.arrays["query_window"]) if "query_window" in retrieved.arrays else 1  # sub-trajectories
    if p.sequence == "none" or n < 2:  # one sub-trajectory: nothing to move on to
        return GOAL.artefact({}, {**meta, **first})
    subgoals = [first] + [_vote(own, retrieved, inputs, cue, q, p.missing == "next") for q in range(1, n)]
    return GOAL.artefact({}, {**meta, **first, "sequencer": sequencer_spec(p.sequence, p.rule(), p.moved_frac),
                              "subgoals": [{k: g[k] for k in ("colour_bin", "source", "anchor", "runners_up") if k in g}
                                           for g in subgoals]})


def _vote(own: Artefact, retrieved: Artefact, inputs, cue: str, query: int, runners_up: bool = False) -> dict:
    """One sub-trajectory's cue: the colour its retrieved windows voted (and its anchor), or where none
    voted, the demo's own colour. ``runners_up``: also the vote's other bins, best first (``missing = "next"``)."""
    colour, votes, anchor = vote_colour(retrieved, inputs["touches"], inputs["paths"],
                                        inputs.get("goals") if cue == "piece" else None, own.meta.get("colour", "tip"),
                                        query)
    if colour is None:
        return {"colour_bin": own.meta["colour_bin"], "source": "own",
                **({"anchor": own.meta["anchor"]} if "anchor" in own.meta else {})}
    return {"colour_bin": int(colour), "source": "retrieved",
            "votes": {str(k): round(v, 6) for k, v in sorted(votes.items())},
            **({"runners_up": sorted((int(b) for b in votes if b != int(colour)), key=lambda b: (-votes[b], b))}
               if runners_up else {}),
            **({"anchor": [round(float(v), 6) for v in anchor]} if cue == "piece" else {})}


# v3: a "moved" sequencer's spec records min_piece_px (v2 artefacts of sequence = "moved" lacked it;
# every other v2 artefact is byte-identical, so nothing downstream of it re-runs)
STAGE = STAGES.add(Stage("goal_vote", 3, GoalVoteParams, GOAL, run, doc=__doc__.splitlines()[0]))
