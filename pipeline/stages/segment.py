"""Stage ``segment``: cut a log into sub-trajectories, windows [start, end) (END EXCLUSIVE).

Play logs: the operator pauses between primitives, so a frame is "still" where the joint speed
``|joint_vel_rad_s|`` (method ``velocity``) or the joint acceleration magnitude (``acceleration``,
rad/s^2, the HAND authors' choice on a real robot: < 0.03 with >= 20 steps at a higher rate) is
below epsilon. Every run of >= ``min_still_steps`` still frames strictly inside the log is a cut,
placed at the run's middle frame. Pieces shorter than ``min_len_steps`` are MERGED into the
previous piece (the first one into the next), never dropped.

Hand logs (``hand_method``): ``pauses`` (default) cuts where the hand itself slows down, as play
is cut where the robot pauses: the tracked hand's speed (px/frame, from the ``track`` input,
smoothed over ``hand_smooth_steps``) has a local minimum below ``hand_slow_frac`` x the log's
median speed. With the demo's ``n_subtasks`` as a hint (meta), the n - 1 slowest such minima are
kept (``hand_pauses.py``); without it, every one. ``even`` is the old rule: an even split into
``n_subtasks`` (null -> ``default_subtasks``); it is also the fallback when no track is given.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import Literal

import numpy as np

from pipeline.config import check
from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import log_kind
from pipeline.tracking.hand_pauses import pause_cuts
from schemas.artefact import Artefact
from schemas.layouts import SEGMENT


@dataclass(frozen=True)
class SegmentParams:
    method: Literal["velocity", "acceleration"] = "velocity"  # play logs
    eps_vel_rad_s: float = 0.01  # velocity: joint speed below this is still (sim pauses: < 0.01; pushing: ~0.02-0.06)
    eps_acc_rad_s2: float = 0.03  # acceleration: |d vel / dt| below this is still
    min_still_steps: int = 1  # a pause must last this many frames to count as a cut
    min_len_steps: int = 3  # shorter pieces are merged into a neighbour (5 Hz: 0.6 s)
    default_subtasks: int = 1  # hand logs whose meta n_subtasks is null (``even``)
    hand_method: Literal["pauses", "even"] = "pauses"  # hand logs: cut where the hand slows | even split
    hand_slow_frac: float = 0.2  # pauses: a cut needs speed < this x the median hand speed (dev seeds: experiments/diag_hand_pauses.py)
    hand_smooth_steps: int = 2  # pauses: moving-average window on the hand speed, frames (dev seeds)
    hand_min_len_steps: int = 5  # pauses: no cut closer than this to another cut or an end

    def __post_init__(self):
        check(self.eps_vel_rad_s > 0, f"eps_vel_rad_s must be > 0, got {self.eps_vel_rad_s}")
        check(self.eps_acc_rad_s2 > 0, f"eps_acc_rad_s2 must be > 0, got {self.eps_acc_rad_s2}")
        check(self.min_still_steps >= 1, f"min_still_steps must be >= 1, got {self.min_still_steps}")
        check(self.min_len_steps >= 1, f"min_len_steps must be >= 1, got {self.min_len_steps}")
        check(self.default_subtasks >= 1, f"default_subtasks must be >= 1, got {self.default_subtasks}")
        check(self.hand_method in ("pauses", "even"), f"hand_method must be pauses or even, got {self.hand_method!r}")
        check(0 < self.hand_slow_frac <= 1, f"hand_slow_frac must be in (0, 1], got {self.hand_slow_frac}")
        check(self.hand_smooth_steps >= 1, f"hand_smooth_steps must be >= 1, got {self.hand_smooth_steps}")
        check(self.hand_min_len_steps >= 1, f"hand_min_len_steps must be >= 1, got {self.hand_min_len_steps}")


def still_runs(still: np.ndarray) -> list[tuple[int, int]]:
    """(T,) bool -> maximal runs [start, end) of True."""
    d = np.diff(np.concatenate([[0], still.astype(np.int8), [0]]))
    return list(zip(np.flatnonzero(d == 1).tolist(), np.flatnonzero(d == -1).tolist()))


def merge_short(cuts: list[int], T: int, min_len: int) -> list[int]:
    """Drop cuts that would leave a piece shorter than ``min_len``: short pieces join the previous
    piece (a short first piece joins the next). Returns the kept cuts, sorted."""
    kept: list[int] = []
    last = 0
    for c in sorted(set(cuts)):
        if 0 < c < T and c - last >= min_len:
            kept.append(c)
            last = c
    if kept and T - kept[-1] < min_len:  # a short tail merges into the piece before it
        kept.pop()
    return kept


def to_bounds(cuts: list[int], T: int) -> np.ndarray:
    edges = [0, *cuts, T]
    return np.array([[a, b] for a, b in zip(edges[:-1], edges[1:])], np.int64).reshape(-1, 2)  # (S, 2)


def play_cuts(ep: Artefact, p: SegmentParams) -> tuple[list[int], str]:
    t_s = ep.arrays["t_ns"].astype(np.float64) / 1e9  # (T,) s
    if "joint_vel_rad_s" in ep.arrays:
        vel = ep.arrays["joint_vel_rad_s"].astype(np.float64)  # (T, J) rad/s
    elif "joint_pos_rad" in ep.arrays:
        vel = np.gradient(ep.arrays["joint_pos_rad"].astype(np.float64), t_s, axis=0)
    else:
        raise StageError("play episode has neither joint_vel_rad_s nor joint_pos_rad. Fix: re-run ingest "
                         "on a log with /joint_states")
    if p.method == "velocity":
        mag, eps = np.linalg.norm(vel, axis=1), f"{p.eps_vel_rad_s} rad/s"  # (T,) rad/s
        still = mag < p.eps_vel_rad_s
    else:
        acc = np.gradient(vel, t_s, axis=0) if len(vel) > 1 else np.zeros_like(vel)  # (T, J) rad/s^2
        mag, eps = np.linalg.norm(acc, axis=1), f"{p.eps_acc_rad_s2} rad/s^2"
        still = mag < p.eps_acc_rad_s2
    T = len(still)
    cuts = [(a + b) // 2 for a, b in still_runs(still) if b - a >= p.min_still_steps and a > 0 and b < T]
    return merge_short(cuts, T, p.min_len_steps), eps


def run(p: SegmentParams, inputs) -> Artefact:
    ep = inputs["episode"]
    kind = log_kind(ep)
    T = int(len(ep.arrays["t_ns"]))
    if T == 0:
        raise StageError("episode has no frames. Fix: re-run ingest")
    if kind == "play":
        cuts, eps = play_cuts(ep, p)
        method, n_sub = p.method, None
    else:
        hint = ep.meta.get("n_subtasks")
        n_sub = hint or p.default_subtasks
        if not isinstance(n_sub, int) or n_sub < 1 or n_sub > T:
            raise StageError(f"hand demo n_subtasks must be an integer in [1, {T}], got {n_sub!r}. "
                             f"Fix: correct the demo's metadata or stages.segment.default_subtasks")
        track = inputs.get("track")
        if p.hand_method == "pauses" and track is not None and len(track.arrays["xy_px"]) == T:
            cuts = pause_cuts(track.arrays["xy_px"], hint, p.hand_slow_frac, p.hand_smooth_steps,
                              p.hand_min_len_steps)
            method, eps = "pauses", f"{p.hand_slow_frac} x median hand speed"
            n_sub = len(cuts) + 1
        else:
            cuts = np.round(np.linspace(0, T, n_sub + 1)).astype(int)[1:-1].tolist()
            method, eps = "even", None
    return SEGMENT.artefact({"bounds": to_bounds(cuts, T)}, {
        "method": method, "epsilon": eps, "n_subtasks": n_sub, "kind": kind, "n_frames": T,
        "min_len_steps": p.min_len_steps if kind == "play" else None,
        "task": ep.meta.get("task"),  # hand demos: the demonstrated task (read by retrieve)
    })


STAGE = STAGES.add(Stage("segment", 2, SegmentParams, SEGMENT, run, doc=__doc__.splitlines()[0]))
