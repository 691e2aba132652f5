"""Stage ``touch``: per sub-trajectory, the colours of what its effector went to.

For each sub-trajectory of a log (play or hand): its contact frame -- the frame of its lowest image
point in its second half (``pipeline.retrieval.visual.contact_frames``), where a reach or a press
seen from the front touches its object -- and the colour histogram around the effector's position there, read in the
sub-trajectory's FIRST frame, before the gripper or hand covered the object
(``pipeline.embedding.objects.touched_histograms``). Retrieval compares the hand's with the play
segments' (``[stages.retrieve] touch_weight``): a reach to the green block and a touch of the red
one share their path and their last frames, not the colour at the point they went to.

Two windows, concatenated: a wide one (``sigma_px``) at the tracked point, and a narrow one
(``tip_sigma_px``, scaled by ``sqrt(tip_weight)``) at the effector's *tip*. The tracked point is
not where the effector touches: the gripper's marker sits above its fingers and the hand's point
is its palm, so at the contact frame the point lies 8-13 px (at 128 px) above the object, while
the sim's blocks lie 8 px apart. ``play_tip_offset_px`` / ``hand_tip_offset_px`` move it to the
tip. They are a calibration, measured once on dev ground truth (``experiments/diag_touch_point.py``: the
contact point minus the projected block, over the dev reaches, rounded to 0.5 px); a lab measures
its own marker's offset the same way, or sets ``tip_weight = 0``.

A third reading, ``moved`` (S,): how much the colours at the tip point changed between the
sub-trajectory's first and its LAST frame, 1 - cos of two ``moved_sigma_px`` windows. A tap leaves
its block where it was (0); a pick takes it away (play's picks 0.23-0.48, its taps 0.00-0.06, at the
10th-90th percentiles, experiments/diag_displacement.py). The 2D path of a pick and of a tap is the
same, down to the block and back up; this tells them apart (``[stages.retrieve] moved_weight``).
With it, ``left`` (S,): where the tip colour stayed, the colour that left the tip point instead (an
object pushed or taken from beside the point the tip landed on), which the goal cue can read instead
of the tip colour (``[stages.goal] colour = "left"``).

Images and tracks only; each side reads its own camera, so a camera that moved between the play
data and the demo moves the point and the frame together. Not in the paper.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.embedding.objects import touched_histograms
from pipeline.embedding.touch import split, tip_colour  # noqa: F401  the features' layout; bench/ imports them from here
from pipeline.errors import StageError
from pipeline.retrieval.index import paths_arrays
from pipeline.retrieval.visual import contact_frames
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of
from schemas.artefact import Artefact
from schemas.layouts import TOUCH


@dataclass(frozen=True)
class TouchParams:
    # Gaussian window around the contact point, px at 128 px. Chosen on dev seeds with
    # experiments/diag_touched_colour.py over {6, 8, 10, 15} (docs/findings/retrieval.md)
    sigma_px: float = 10.0
    # The narrow window at the effector's tip (px at 128 px) and its weight beside the wide one
    # (0 = no tip window). Chosen on dev seeds with experiments/diag_touched_colour.py over sigma
    # {0.75 .. 4} x weight {0.5 .. 8} (docs/findings/retrieval.md); below 1.5 px a camera shift breaks it.
    tip_sigma_px: float = 1.75
    tip_weight: float = 4.0
    # From the tracked point to the tip, (dx, dy) px at 128 px, per kind of log. Calibrated on dev
    # ground truth (experiments/diag_touch_point.py); (0, 0) when the tracked point is the tip.
    play_tip_offset_px: tuple[float, float] = (0.0, 12.5)
    hand_tip_offset_px: tuple[float, float] = (5.5, 8.0)
    # The window ``moved`` compares, px at 128 px. Chosen on dev seeds with experiments/diag_displacement.py
    # over {4, 8}: at 8 the hand's and play's readings of the same task agree (pick 0.37-0.49 and 0.23-0.48)
    moved_sigma_px: float = 8.0

    def __post_init__(self):
        check(self.sigma_px > 0, f"sigma_px must be > 0, got {self.sigma_px}")
        check(self.tip_sigma_px > 0, f"tip_sigma_px must be > 0, got {self.tip_sigma_px}")
        check(self.tip_weight >= 0, f"tip_weight must be >= 0 (0 = no tip window), got {self.tip_weight}")
        check(self.moved_sigma_px > 0, f"moved_sigma_px must be > 0, got {self.moved_sigma_px}")
        for name in ("play_tip_offset_px", "hand_tip_offset_px"):
            v = getattr(self, name)
            check(len(v) == 2 and all(np.isfinite(v)), f"{name} must be (dx, dy) px, got {v}")

    def tip_offset_px(self, kind: str | None) -> tuple[float, float]:
        """(dx, dy) px at 128 px from a ``kind`` log's tracked point to its effector's tip."""
        return self.hand_tip_offset_px if kind == "hand" else self.play_tip_offset_px


def features(p: TouchParams, frames: np.ndarray, xy_px: np.ndarray, starts: np.ndarray, contacts: np.ndarray,
             kind: str | None) -> np.ndarray:
    """(S, D) float32: the wide window's histograms, then sqrt(tip_weight) x the tip window's (if any).
    ``frames`` (T, H, W, 3) uint8, ``xy_px`` (T, 2) the track, ``starts`` / ``contacts`` (S,) frames."""
    hist = touched_histograms(frames, xy_px, starts, contacts, p.sigma_px)  # (S, D0)
    if not p.tip_weight:
        return hist
    tip = touched_histograms(frames, xy_px, starts, contacts, p.tip_sigma_px, p.tip_offset_px(kind))  # (S, D0)
    return np.concatenate([hist, np.float32(np.sqrt(p.tip_weight)) * tip], axis=1)  # (S, 2 D0)


# ``left``: another object than the tip's left the tip point. The tip colour's share of the window fell by
# under STAY_MAX (it stayed), and the colour that fell most held at least LEFT_SHARE of the first frame's
# window, fell by at least LEFT_MIN and is another hue. Counted on dev play (experiments/diag_displacement.py,
# "stayed"): push left's cue moves to the block in 69% of its sub-trajectories, 2-11% of the others'
STAY_MAX, LEFT_MIN, LEFT_SHARE = 0.3, 0.2, 0.1


def tip_point_colours(p: TouchParams, frames: np.ndarray, xy_px: np.ndarray, bounds: np.ndarray,
                      contacts: np.ndarray, kind: str | None) -> tuple[np.ndarray, np.ndarray]:
    """(S, D0) the colours in a ``moved_sigma_px`` window at each sub-trajectory's tip point (its contact
    frame's), read in its first frame, and (S, D0) read in its last frame (``objects.touched_histograms``)."""
    off = p.tip_offset_px(kind)
    first = touched_histograms(frames, xy_px, bounds[:, 0], contacts, p.moved_sigma_px, off)
    last = touched_histograms(frames, xy_px, bounds[:, 1] - 1, contacts, p.moved_sigma_px, off)
    return first, last


def moved(p: TouchParams, frames: np.ndarray, xy_px: np.ndarray, bounds: np.ndarray, contacts: np.ndarray,
          kind: str | None, tip_bins: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray]:
    """-> ``moved`` (S,) float32 in [0, 1]: 1 - cos between the colours at each sub-trajectory's tip
    point (its contact frame's) in its first and in its last frame, 1 where either window holds no
    colour at all; and ``left`` (S,) int64: where the tip colour ``tip_bins`` (S,) (-1 = none) stayed,
    the colour that left instead (the rule of ``STAY_MAX``), else -1: an object pushed or taken from
    beside the point the tip landed on ([stages.goal] colour = "left"). All -1 without ``tip_bins``.
    ``bounds`` (S, 2) [start, end) frames, the rest as in ``features``."""
    first, last = tip_point_colours(p, frames, xy_px, bounds, contacts, kind)  # (S, D0) each
    norm = np.linalg.norm(first, axis=1) * np.linalg.norm(last, axis=1)  # (S,)
    cos = np.where(norm > 0.5, (first * last).sum(1) / np.maximum(norm, 1e-12), 0.0)
    drop = first - last  # (S, D0) each colour's fall in share
    left = np.full(len(first), -1, np.int64)
    for s, c in enumerate([] if tip_bins is None else np.asarray(tip_bins, np.int64)):
        j = int(np.argmax(np.where(first[s] >= LEFT_SHARE, drop[s], -1.0)))
        if c >= 0 and drop[s, c] < STAY_MAX and drop[s, j] >= LEFT_MIN and j // 2 != c // 2:  # j // 2: its hue
            left[s] = j
    return np.clip(1.0 - cos, 0.0, 1.0).astype(np.float32), left


def run(p: TouchParams, inputs) -> Artefact:
    ep, tr = inputs["episode"], inputs["track"].require("track")
    rel, off, bounds = paths_arrays(inputs["paths"].require("paths"), "touch")
    _, frames = frames_of(ep, tr.meta.get("camera", ""))  # the track's camera
    xy = np.asarray(tr.arrays["xy_px"], np.float32)  # (T, 2) px, filled
    if len(xy) != len(frames) or (len(bounds) and bounds[-1, 1] > len(frames)):
        raise StageError(f"touch: the track has {len(xy)} points, the episode {len(frames)} frames and the paths "
                         f"end at frame {int(bounds[-1, 1]) if len(bounds) else 0}. Fix: re-run track and paths "
                         "on this episode")
    contact = contact_frames(rel, off, bounds[:, 0])  # (S,)
    kind = tr.meta.get("kind")
    hist = features(p, frames, xy, bounds[:, 0], contact, kind)  # (S, D)
    tips = np.array([-1 if c is None else c for c in (tip_colour(h, p.tip_weight) for h in hist)], np.int64)  # (S,)
    moved_s, left_s = moved(p, frames, xy, bounds, contact, kind, tips)  # (S,), (S,)
    offset = p.tip_offset_px(kind)
    return TOUCH.artefact({"hist": hist, "contact": contact.astype(np.int64),
                           "moved": moved_s, "left": left_s,
                           "xy_px": xy[contact].reshape(-1, 2).astype(np.float32)},
                          {"sigma_px": float(p.sigma_px), "tip_sigma_px": float(p.tip_sigma_px),
                           "tip_weight": float(p.tip_weight), "moved_sigma_px": float(p.moved_sigma_px),
                           "tip_offset_px": [float(v) for v in offset],
                           "camera": tr.meta.get("camera"), "dim": int(hist.shape[1]), "kind": kind})


STAGE = STAGES.add(Stage("touch", 6, TouchParams, TOUCH, run, doc=__doc__.splitlines()[0]))
