"""The goal cue: where in the robot's view the thing the demo touched is (issue 11).

A base policy that sees only frames and joints averages over which block to go to
(docs/findings/policy.md). Given one more proprio array, ``target_px``, it goes where that says:
on dev seeds the base alone, without a fine-tune, went from 0 to 9 of 20 reaches, 0 to 18 of 20
presses and 12 to 19 of 20 door closes (``experiments/oracle_goal.py --target colour``). The cue needs no
ground truth, in play or at evaluation:

- **play** (stage ``goal``): every frame of a sub-trajectory gets the centroid, in the sub-trajectory's
  first frame, of the colour its effector's tip touched (stage ``touch``, ``embedding.touch.tip_colour``), or
  where the tip held none, of the wide window's strongest colour (``segment_colour``): with cue
  "piece" (the default) only of that colour's connected piece nearest the tip point at contact.
  Where neither window holds a colour, the tip point itself; outside every sub-trajectory, the
  tracked point.
- **evaluation / deployment** (``GoalEnv``): the demo's goal colour is located once, in the episode's
  first frame of the same camera, and kept, as in play (a long-horizon demo with a sequenced cue:
  one colour per sub-trajectory, each located when the sequencer moves on; issue 27). That colour is the one the robot touched in
  the play segments retrieved for the demo (stage ``goal_vote``: the same ``segment_colour``, voted
  by retrieval weight), and its piece the one nearest those segments' own play cues (``anchor``);
  the base alone gets the demo's own tip colour and tip point (stage ``goal``).

Units: (x, y) over the image size, in [0, 1]; the same camera as the play logs' ``touch``.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from pipeline.embedding.touch import split, tip_colour
from pipeline.errors import StageError
from pipeline.policy.locate import colour_centroid, jpeg_round_trip
from pipeline.policy.observation import observation

GOAL_KEY = "target_px"  # the proprio array: (T, 2) (x, y) / image size
GOALS = ("none", "touch_colour")  # [stages.pretrain] goal: the registry of cues
# [stages.goal] cue: where a colour is. "piece": its connected piece nearest the effector's tip point
# (play) or the retrieved play segments' own cues (evaluation); "centroid": all its pixels (goal v2)
CUES = ("piece", "centroid")
CENTRE = (0.5, 0.5)  # where the colour is nowhere in view
# [stages.goal_vote] missing: where the cue points when the voted colour is nowhere in the first frame.
# "centre": the image centre; "anchor": the anchor (the retrieved play segments' own cues' mean), where given;
# "next": the runner-up colours of the vote, best first, the first one in view (its piece nearest the
# anchor), else the anchor. Play's JPEG frames can split one object between two bins, and the vote may
# then win with the bin a clean render does not hold (docs/findings/affordances.md)
MISSING = ("centre", "anchor", "next")
# [stages.goal] colour: which colour a sub-trajectory's cue is. "tip": the colour at the effector's tip
# (touch hist); "left": where the tip colour stayed, the colour that left the tip point between the first
# and last frame instead (touch ``left``: an object pushed or taken from beside the point the tip landed
# on), else the tip colour. On the affordances world's dev play it moves 69% of push left's cues to the
# block (experiments/diag_displacement.py)
COLOURS = ("tip", "left")
# [stages.goal] between: play's cue on the frames outside every sub-trajectory (the operator's pauses).
# "track": the tracked point (goal v3, every stored base); "next": the next sub-trajectory's cue, so a
# pause already points where the next primitive goes and the base learns to start it from the state
# the last one left, as a sequenced cue moves on at evaluation (issue 27)
BETWEEN = ("track", "next")
# [stages.goal] place: play's cue once a sub-trajectory has picked something up. "none": the picked
# object's cue to the end (goal v3, every stored base). "release": in a sub-trajectory whose gripper
# command closes and later opens again (a pick-and-place), the frames from the close on point at the
# effector's tip where the command opened (where the object was put), so the cue says where to carry
# it. The base then need not place from memory (docs/findings/cook.md, section 1c; issue 27)
PLACES = ("none", "release")


def locate_goal(first_frame: np.ndarray, colour_bin: int, near=None, missing: str = "centre",
                runners_up=(), jpeg_quality: int = 0) -> np.ndarray:
    """The goal cue an episode keeps: ``colour_bin`` (its piece nearest ``near`` where given) located in
    the episode's first (H, W, 3) uint8 frame of the goal camera -> (2,) float32 (x, y) / size. Where
    the colour is not in view: the image centre, or with ``missing = "anchor"`` ``near`` itself, or with
    ``missing = "next"`` the first of ``runners_up`` (the vote's other bins, best first) in view, else
    ``near`` (one of ``MISSING``). ``jpeg_quality`` > 0: the frame goes through JPEG at that quality
    first, as the play logs' frames did (``[stages.goal_vote] cue_jpeg``). Evaluation (``GoalEnv``) and
    the deployed runtime (pipeline/deploy/) both call this."""
    if missing not in MISSING:
        raise StageError(f"goal cue: missing must be one of {MISSING}, got {missing!r}. Fix: set "
                         "[stages.goal_vote] missing to one of them and re-run goal_vote")
    near = None if near is None else np.asarray(near, np.float32).reshape(2)
    first_frame = jpeg_round_trip(first_frame, jpeg_quality)
    for b in [int(colour_bin), *(int(r) for r in runners_up if missing == "next")]:
        c = colour_centroid(first_frame, b, near)
        if c is not None:
            return c
    return near.copy() if missing in ("anchor", "next") and near is not None else np.float32(CENTRE)


def locate_subgoal(frame: np.ndarray, subgoal: Mapping[str, Any], missing: str = "centre",
                   jpeg_quality: int = 0) -> np.ndarray:
    """A long-horizon demo's next cue: ``subgoal`` ({colour_bin, anchor?}, goal_vote's ``subgoals``)
    located in ``frame`` as ``locate_goal`` locates the first. ``GoalEnv`` and the deployed runtime both
    call it when their sequencer moves on."""
    return locate_goal(frame, int(subgoal["colour_bin"]), subgoal.get("anchor"), missing, subgoal.get("runners_up", ()),
                       jpeg_quality)


@dataclass(frozen=True)
class Cue:
    """How a demo's goal cue is located, as goal_vote wrote it in its meta (``from_meta``): read in one
    place for evaluation (``GoalEnv.from_cue``) and the deployed runtime (pipeline/deploy/runtime.py),
    so a new setting reaches both or neither."""
    colour_bin: int
    anchor: Any = None                  # (2,) (x, y) / size: the colour's piece nearest it, or None
    missing: str = "centre"             # one of MISSING
    runners_up: tuple[int, ...] = ()    # missing = "next": the vote's other bins, best first
    jpeg_quality: int = 0               # [stages.goal_vote] cue_jpeg; 0 = the frame as rendered
    subgoals: tuple[dict, ...] = ()     # a long-horizon demo: one {colour_bin, anchor} per sub-trajectory
    sequencer: Any = None               # the sequencer's settings (pipeline/policy/sequencer.py)

    @classmethod
    def from_meta(cls, meta: Mapping[str, Any]) -> "Cue":
        if meta.get("colour_bin") is None:
            raise StageError("goal cue: its metadata holds no colour_bin (a play log's goal, not a hand demo's "
                             "vote). Fix: pass goal_vote's artefact (or an exported policy's hand.goal)")
        return cls(int(meta["colour_bin"]), meta.get("anchor"), str(meta.get("missing", "centre")),
                   tuple(int(b) for b in meta.get("runners_up", ())), int(meta.get("cue_jpeg", 0)),
                   tuple(meta.get("subgoals") or ()), meta.get("sequencer"))

    def first(self, frame: np.ndarray) -> np.ndarray:
        """The cue at an episode's first (H, W, 3) uint8 frame -> (2,) (x, y) / size (``locate_goal``)."""
        return locate_goal(frame, self.colour_bin, self.anchor, self.missing, self.runners_up, self.jpeg_quality)

    def subgoal(self, frame: np.ndarray, k: int) -> np.ndarray:
        """Sub-trajectory ``k``'s cue, located in ``frame`` when the sequencer moves on to it."""
        return locate_subgoal(frame, self.subgoals[k], self.missing, self.jpeg_quality)

    def new_sequencer(self, camera: str = "external"):
        """A fresh sequencer for this cue's subgoals, watching ``camera`` where its rule looks (None for a
        one-step demo)."""
        from pipeline.policy.sequencer import make_sequencer
        return make_sequencer(self.sequencer, len(self.subgoals), self.subgoals, camera, self.jpeg_quality)


def tip_points(contact_xy_px: np.ndarray, tip_offset_px: tuple[float, float], size: int) -> np.ndarray:
    """The touch stage's contact points (S, 2) px -> the effector tip at contact (S, 2), (x, y) / size
    (``tip_offset_px`` is given at 128 px)."""
    return ((np.asarray(contact_xy_px, np.float32) + np.float32(tip_offset_px) * size / 128.0)
            / np.float32(size)).reshape(-1, 2)


def grasp_release(grip: np.ndarray, a: int, b: int) -> tuple[int, int] | None:
    """The gripper command (T,) (> 0 closes) over a sub-trajectory [a, b) -> (the first frame it closes
    after being open, the first frame it opens again after that), or None where it does not do both
    (a push, a tap, a pick that is still held at the end)."""
    shut = np.asarray(grip[a:b], np.float32) > 0  # (b - a,)
    closes = np.nonzero(~shut[:-1] & shut[1:])[0] + 1
    if not len(closes):
        return None
    c = int(closes[0])
    opens = np.nonzero(shut[c:-1] & ~shut[c + 1:])[0] + c + 1
    return (a + c, a + int(opens[0])) if len(opens) else None


def play_goal(frames: np.ndarray, track_xy_px: np.ndarray, bounds: np.ndarray, hist: np.ndarray,
              contact_xy_px: np.ndarray, tip_offset_px: tuple[float, float], tip_weight: float,
              cue: str = "piece", left: np.ndarray | None = None, between: str = "track",
              grip: np.ndarray | None = None, place: str = "none") -> np.ndarray:
    """One play log -> (T, 2) float32 ``target_px``.

    ``frames`` (T, H, W, 3) uint8 of the touch stage's camera, ``track_xy_px`` (T, 2) its track,
    ``bounds`` (S, 2) sub-trajectories [start, end), ``hist`` (S, D) and ``contact_xy_px`` (S, 2) the
    touch stage's features and contact points, ``tip_offset_px`` (dx, dy) at 128 px. ``cue`` (one of
    ``CUES``): "piece" locates the colour's piece nearest the tip point, "centroid" all of its pixels.
    ``left`` (S,) the touch stage's colour that left each tip point (-1 = none): that colour first.
    ``between`` (one of ``BETWEEN``): the frames before each sub-trajectory and after the one before it
    get its cue ("next") or keep the tracked point ("track"). ``place`` (one of ``PLACES``) with
    ``grip`` (T,) the gripper command: "release" points a pick-and-place's frames from the grasp on at
    the tip point where the gripper opened (``grasp_release``)."""
    if between not in BETWEEN:
        raise StageError(f"goal: between must be one of {BETWEEN}, got {between!r}. Fix: set [stages.goal] between")
    if place not in PLACES:
        raise StageError(f"goal: place must be one of {PLACES}, got {place!r}. Fix: set [stages.goal] place")
    if place != "none" and (grip is None or len(grip) != len(track_xy_px)):
        raise StageError(f"goal: place = {place!r} reads the gripper command of every frame, got "
                         f"{None if grip is None else len(grip)} for {len(track_xy_px)} frames. Fix: set [stages.goal] "
                         "gripper_dim to the action's gripper channel, or place = \"none\"")
    size = frames.shape[2]
    out = np.asarray(track_xy_px, np.float32) / np.float32(size)  # (T, 2)
    tip = tip_points(contact_xy_px, tip_offset_px, size)
    gap_from = 0  # the first frame after the previous sub-trajectory
    for s, (a, b) in enumerate(np.asarray(bounds, int)):
        colour = segment_colour(hist[s], tip_weight, -1 if left is None else int(left[s]))
        c = None if colour is None else colour_centroid(frames[a], colour, tip[s] if cue == "piece" else None)
        out[a:b] = tip[s] if c is None else c
        gr = grasp_release(grip, a, b) if place == "release" else None
        if gr is not None:  # carrying: the tip point where the gripper opened
            out[gr[0]:b] = tip_points(np.asarray(track_xy_px)[gr[1]][None], tip_offset_px, size)[0]
        if between == "next":
            out[gap_from:a] = out[a]
        gap_from = max(gap_from, b)
    return out


def demo_colour(hist: np.ndarray, tip_weight: float, left: np.ndarray | None = None) -> tuple[int, int]:
    """A hand demo's touch ``hist`` (S, D) -> (the colour bin to look for, the sub-trajectory it is
    from): with ``left`` (S,), the first sub-trajectory's colour that left its tip point; else its
    first sub-trajectory's tip colour, else the first one's with a tip colour, else the first wide
    window's strongest bin."""
    if left is not None:
        for s, c in enumerate(np.asarray(left)):
            if c >= 0:
                return int(c), s
    for s, h in enumerate(hist):
        c = tip_colour(h, tip_weight)
        if c is not None:
            return c, s
    return int(np.argmax(split(hist[0])[0])), 0


def segment_colour(hist: np.ndarray, tip_weight: float, left: int = -1) -> int | None:
    """One sub-trajectory's (D,) touch features -> ``left`` where >= 0 (the colour that left its tip
    point, [stages.goal] colour = "left"), else its tip colour, else its wide window's strongest bin,
    else None (neither window holds object colour: a norm under half a full window's)."""
    if left >= 0:
        return int(left)
    c = tip_colour(hist, tip_weight)
    if c is not None:
        return c
    wide = split(hist)[0]
    return int(np.argmax(wide)) if np.linalg.norm(wide) >= 0.5 else None


def touch_left(touch, colour: str) -> np.ndarray | None:
    """A touch artefact's ``left`` (S,) where the [stages.goal] ``colour`` rule reads it, else None."""
    if colour not in COLOURS:
        raise StageError(f"goal: colour must be one of {COLOURS}, got {colour!r}. Fix: set [stages.goal] colour")
    if colour == "tip":
        return None
    if "left" not in touch.arrays:
        raise StageError("goal: colour = \"left\" needs the touch stage's `left` (touch v6). Fix: "
                         "`hand run touch goal`, or set [stages.goal] colour = \"tip\"")
    return np.asarray(touch.arrays["left"], np.int64)


def vote_colour(retrieved, touches: Mapping[str, Any], paths: Mapping[str, Any],
                goals: Mapping[str, Any] | None = None, colour: str = "tip",
                query: int = 0) -> tuple[int | None, dict[int, float], np.ndarray | None]:
    """The colour the robot touched in the play sub-trajectories retrieved for a demo's sub-trajectory
    ``query`` (the first by default): each window votes its sub-trajectory's ``segment_colour`` (under the
    [stages.goal] ``colour`` rule) with its retrieval weight. -> (the winning bin, or None without windows; {bin: summed weight}; with the play logs'
    ``goals``, the anchor: the weighted mean (2,) of the play goal cues, (x, y) / size, of the
    sub-trajectories that voted for the winner, which picks that colour's piece at evaluation).

    Why not the demo's own tip colour: hand and gripper can touch one object on different parts (the
    microwave: the hand's tip lands on the pink handle, the gripper's on the white door) and the
    brightness split puts one object in two bins; the retrieved play segments use the robot's own
    colours, the ones the base's play goals were read in."""
    a = retrieved.arrays
    votes: dict[int, float] = {}
    cues: dict[int, list[tuple[float, np.ndarray]]] = {}  # bin -> [(weight, the sub-trajectory's play cue)]
    for j in np.nonzero(np.asarray(a["query"]) == int(query))[0]:
        lid = retrieved.meta["log_ids"][int(a["log_index"][j])]
        if lid not in touches or lid not in paths:
            raise StageError(f"retrieved window {j} names play log {lid[:12]}, which has no touch or paths "
                             "artefact. Fix: re-run touch and paths on the play set, then retrieval")
        bounds = np.asarray(paths[lid].arrays["bounds"])
        start = int(a["window"][j, 0])
        seg = np.nonzero((bounds[:, 0] <= start) & (start < bounds[:, 1]))[0]
        if not len(seg):
            continue  # a window outside every sub-trajectory (other paths than the index's): no vote
        tc, s = touches[lid], int(seg[0])
        left = touch_left(tc, colour)
        c = segment_colour(np.asarray(tc.arrays["hist"])[s], float(tc.meta["tip_weight"]),
                           -1 if left is None else int(left[s]))
        if c is not None:
            votes[c] = votes.get(c, 0.0) + float(a["weight"][j])
            if goals is not None:
                if lid not in goals:
                    raise StageError(f"retrieved window {j} names play log {lid[:12]}, which has no goal "
                                     "artefact. Fix: `hand run goal` on the play set")
                cue = np.asarray(goals[lid].arrays[GOAL_KEY], np.float64)[int(bounds[s, 0])]
                cues.setdefault(c, []).append((float(a["weight"][j]), cue))
    if not votes:
        return None, {}, None
    win = max(sorted(votes), key=lambda c: votes[c])
    if goals is None:
        return win, votes, None
    w = np.array([t[0] for t in cues[win]], np.float64)
    pts = np.array([t[1] for t in cues[win]], np.float64)  # (n, 2)
    anchor = (w[:, None] * pts).sum(0) / w.sum() if w.sum() > 0 else pts.mean(0)
    return win, votes, anchor.astype(np.float32)


def with_goals(episodes: Mapping[str, Any], goals: Mapping[str, Any] | None) -> dict[str, Any]:
    """Episode artefacts with their log's ``target_px`` added (the goal stage's output per log id)."""
    from schemas.artefact import Artefact

    if goals is None:
        raise StageError("the base policy reads a goal cue (proprio 'target_px') but the stage got no `goal` "
                         "input. Fix: wire it in dags/graph.py (In('goals', 'goal', ...)), or pretrain with "
                         "[stages.pretrain] goal = \"none\"")
    out = {}
    for lid, ep in episodes.items():
        if lid not in goals:
            raise StageError(f"play log {lid[:12]} has no goal artefact. Fix: `hand run goal` on the play set")
        g = np.asarray(goals[lid].arrays[GOAL_KEY], np.float32)
        if len(g) != len(ep.arrays["action"]):
            raise StageError(f"play log {lid[:12]}: its goal has {len(g)} rows, the episode "
                             f"{len(ep.arrays['action'])} frames. Fix: re-run `hand run goal` on it")
        out[lid] = Artefact(ep.schema, ep.version, {**ep.arrays, GOAL_KEY: g}, ep.meta)
    return out


class GoalEnv:
    """An evaluation env with ``target_px`` in every observation: ``colour_bin`` located in the first
    frame of ``camera`` after each reset (the image centre where it is not in view), then kept.
    ``near`` (2,) (x, y) / size: locate only that colour's piece nearest it (cue "piece"); ``missing``
    (and ``runners_up``, the vote's other bins for "next"): where the cue points when the colour is not in
    view; ``jpeg_quality``: the frame's JPEG round trip first (``locate_goal``). A long-horizon demo's
    ``subgoals`` ([{colour_bin, anchor}], one per sub-trajectory, the first = ``colour_bin``'s) with a
    ``sequencer`` (pipeline/policy/sequencer.py): after each step the sequencer reads that step's
    ``observation`` and, when it moves on, the next subgoal is located in that step's frame.
    ``scored`` is the wrapped env, which the rollout loop scores with; a policy is never handed this
    wrapper, only each step's ``observation`` (pipeline/policy/observation.py)."""

    def __init__(self, env, colour_bin: int, camera: str, near=None, missing: str = "centre",
                 subgoals: list[dict] | None = None, sequencer=None, runners_up=(), jpeg_quality: int = 0):
        self.scored, self.camera = env, camera
        # what is located, and how: the one locator evaluation and the deployed runtime share
        self.cue = Cue(int(colour_bin), near, missing, tuple(int(b) for b in runners_up), int(jpeg_quality),
                       tuple(subgoals or ()))
        self.target = np.float32(CENTRE)
        # a long-horizon demo: one {colour_bin, anchor} per sub-trajectory, moved on by ``sequencer``
        # (pipeline/policy/sequencer.py), which is handed each step's ``observation`` and nothing else
        self.sequencer = sequencer if self.cue.subgoals else None
        self.cues: list[np.ndarray] = []  # the cue of each sub-trajectory, as located when it began
        self._trace: list[tuple[float, float, int, float]] = []  # per observation: cue x, y, subtask, signal

    @classmethod
    def from_cue(cls, env, cue: Cue, camera: str) -> "GoalEnv":
        """``env`` with ``cue`` (``Cue.from_meta`` of a goal_vote artefact) located in ``camera``."""
        genv = cls(env, cue.colour_bin, camera)
        genv.cue, genv.sequencer = cue, cue.new_sequencer(camera)
        return genv

    def _with(self, obs: dict) -> dict:
        return {**obs, GOAL_KEY: self.target.copy()}

    def _frame(self, obs: dict) -> np.ndarray:
        frames = obs["frames"]
        if self.camera not in frames:
            raise StageError(f"the goal cue is located in camera {self.camera!r}, which the env does not render "
                             f"(it gives {sorted(frames)}). Fix: include {self.camera!r} in the policy's cameras")
        return np.asarray(frames[self.camera])

    def reset(self, task, seed, *args, **kwargs) -> dict:
        obs = self.scored.reset(task, seed, *args, **kwargs)
        self.target = self.cue.first(self._frame(obs))
        self.cues = [self.target.copy()]
        if self.sequencer is not None:
            self.sequencer.reset()
            self._trace = [(*self.target.tolist(), 0, 0.0)]
        return self._with(obs)

    def step(self, action) -> dict:
        obs = self.scored.step(action)
        if self.sequencer is not None:
            before = self.sequencer.k
            if self.sequencer.step(observation(obs)) != before:  # sensors only: never the wrapped env's state
                self.target = self.cue.subgoal(self._frame(obs), self.sequencer.k)
                self.cues.append(self.target.copy())
            self._trace.append((*self.target.tolist(), self.sequencer.k, self.sequencer.speed))
        return self._with(obs)

    @property
    def k(self) -> int:
        """The active sub-trajectory (0 without a sequencer)."""
        return self.sequencer.k if self.sequencer is not None else 0

    def trace(self) -> dict[str, np.ndarray]:
        """With a sequencer, per observation of the episode: ``cue`` (T, 2) (x, y) / size, ``subtask``
        (T,) the active sub-trajectory, ``switch_signal`` (T,) the sequencer's input (the arm's joint
        speed, rad/s): the journey's timeline. Empty without one."""
        if self.sequencer is None or not self._trace:
            return {}
        t = np.asarray(self._trace, np.float32)
        return {"cue": t[:, :2], "subtask": t[:, 2].astype(np.int32), "switch_signal": t[:, 3]}

    def switched_at(self) -> list[int]:
        """The steps at which the sequencer moved the cue on (empty without one): a policy-side record,
        for the report's switch-time diagnostic."""
        return list(self.sequencer.switched_at) if self.sequencer is not None else []

    # Scoring, for the rollout loop only (never a policy input). Nothing else of the wrapped env is
    # forwarded: no __getattr__, so ``env.world`` or ``env.tracker`` is an AttributeError here.
    def success(self) -> bool:
        return self.scored.success()

    def progress(self) -> float:
        return self.scored.progress()

    def subtask_success(self) -> dict | None:
        return self.scored.subtask_success() if hasattr(self.scored, "subtask_success") else None

    def diagnostics(self) -> dict:
        return self.scored.diagnostics() if hasattr(self.scored, "diagnostics") else {}

    def rivals(self) -> dict:
        return self.scored.rivals() if hasattr(self.scored, "rivals") else {}

    def close(self) -> None:
        if hasattr(self.scored, "close"):
            self.scored.close()
