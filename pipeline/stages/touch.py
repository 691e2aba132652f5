"""Stage ``touch``: per sub-trajectory, the colours of what its effector went to.

For each sub-trajectory of a log (play or hand): its contact frame -- the frame of its lowest image
point in its second half (``pipeline.retrieval.visual.contact_frames``), where a reach or a press
seen from the front touches its object -- and the colour histogram around the effector's position there, read in the
sub-trajectory's FIRST frame, before the gripper or hand covered the object
(``pipeline.embedding.objects.touched_histograms``). Retrieval compares the hand's with the play
segments' (``[stages.retrieve] touch_weight``): a reach to the green block and a touch of the red
one share their path and their last frames, not the colour at the point they went to.

Images and tracks only; each side reads its own camera, so a camera that moved between the play
data and the demo moves the point and the frame together. Not in the paper.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.config import check
from pipeline.embedding.objects import touched_histograms
from pipeline.errors import StageError
from pipeline.retrieval.index import _paths_arrays
from pipeline.retrieval.visual import contact_frames
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of
from schemas.artefact import Artefact
from schemas.layouts import TOUCH


@dataclass(frozen=True)
class TouchParams:
    # Gaussian window around the contact point, px at 128 px. Chosen on dev seeds with
    # bench/diag_touched_colour.py over {6, 8, 10, 15} (bench/RETRIEVAL.md)
    sigma_px: float = 10.0

    def __post_init__(self):
        check(self.sigma_px > 0, f"sigma_px must be > 0, got {self.sigma_px}")


def run(p: TouchParams, inputs) -> Artefact:
    ep, tr = inputs["episode"], inputs["track"].require("track")
    rel, off, bounds = _paths_arrays(inputs["paths"].require("paths"), "touch")
    _, frames = frames_of(ep, tr.meta.get("camera", ""))  # the track's camera
    xy = np.asarray(tr.arrays["xy_px"], np.float32)  # (T, 2) px, filled
    if len(xy) != len(frames) or (len(bounds) and bounds[-1, 1] > len(frames)):
        raise StageError(f"touch: the track has {len(xy)} points, the episode {len(frames)} frames and the paths "
                         f"end at frame {int(bounds[-1, 1]) if len(bounds) else 0}. Fix: re-run track and paths "
                         "on this episode")
    contact = contact_frames(rel, off, bounds[:, 0])  # (S,)
    hist = touched_histograms(frames, xy, bounds[:, 0], contact, p.sigma_px)  # (S, D)
    return TOUCH.artefact({"hist": hist, "contact": contact.astype(np.int64),
                           "xy_px": xy[contact].reshape(-1, 2).astype(np.float32)},
                          {"sigma_px": float(p.sigma_px), "camera": tr.meta.get("camera"), "dim": int(hist.shape[1]),
                           "kind": tr.meta.get("kind")})


STAGE = STAGES.add(Stage("touch", 2, TouchParams, TOUCH, run, doc=__doc__.splitlines()[0]))
