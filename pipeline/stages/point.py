"""Stage ``point``: one query point on the gripper (play) or the hand (hand) at the middle frame.

The paper queries the MIDDLE frame (the public code used the first), where the gripper or hand
is most likely in view. Backends (``pipeline.tracking``): ``colour`` (offline default, a
colour-blob detector -- in the sim the orange gripper marker and the skin-coloured hand; where
the target is hidden at the middle frame it takes the nearest frame where it is in full view;
behaviour on real footage in ``colour_pointer.py``), ``fixed`` (a configured pixel at a
configured frame), ``molmo`` (Molmo-7B-D from a local folder, GPU). Output coordinates use the
image-extent convention (pixel i covers [i, i + 1)), like the simulator's ground truth.
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

from pipeline.config import check
from pipeline.params import backend_view
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of, log_kind
from pipeline.tracking import PIXEL_CENTRE, POINTER_MODULES, get_pointer
from pipeline.tracking.effector import EffectorColours
from pipeline.tracking.molmo import PROMPTS
from schemas.artefact import Artefact
from schemas.layouts import POINT


@dataclass(frozen=True)
class PointParams(EffectorColours):
    backend: str = "colour"  # colour | fixed | molmo
    camera: str = ""  # "" = "external" if the episode has it, else its first camera
    frame: int = -1  # query frame; -1 = the middle frame T // 2
    # colour: the effector's colour model, EffectorColours' fields (pipeline/tracking/effector.py:
    # play_rgb, hand_rgb, the hue/gain models and tolerances, hand_centre, flat_tol, the minimum
    # blob areas). The embedders read the same fields from this section (EmbedParams.effector).
    # hand: added to the located face centre (a keypoint calibration; 0 on real footage). The sim's
    # sleeve hides the back of the palm, so the face centre sits ~(1.4, 0.5) px from the palm-top
    # ground truth; a config may set the offset measured on other sim demos (see the tracking report).
    # It reaches track and touch through this stage's artefact; the embedders do not use it.
    hand_offset_px: tuple[float, float] = (0.0, 0.0)
    fallback: Literal["motion", "fail"] = "motion"  # colour: no blob -> the moving blob (else an error)
    search_frames: int = 10  # if the target is not at the query frame, try up to this many frames away
    fixed_xy_px: tuple[float, float] = (0.5, 0.5)  # fixed: the point (x right, y down; pixel i's centre is i + 0.5)
    molmo_dir: str = ""  # molmo: local folder of Molmo-7B-D weights
    prompt_play: str = PROMPTS["play"]
    prompt_hand: str = PROMPTS["hand"]

    # Which backend owns which field (pipeline/params.py): only the selected backend's enter the run key.
    BACKEND_FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {
        "colour": ("play_rgb", "hand_rgb", "play_model", "hand_model", "play_hue_tol_deg", "play_min_sat",
                   "play_min_value", "play_tol", "hand_tol", "play_gain", "hand_gain", "hand_centre",
                   "hand_offset_px", "flat_tol", "play_min_area_px", "hand_min_area_px", "fallback", "search_frames"),
        "fixed": ("fixed_xy_px",),
        "molmo": ("molmo_dir", "prompt_play", "prompt_hand"),
    }
    WEIGHT_FIELDS: ClassVar[tuple[str, ...]] = ("molmo_dir",)  # keyed by the files' sha256, not the path

    def __post_init__(self):
        check(self.backend in POINTER_MODULES, f"backend must be one of {sorted(POINTER_MODULES)}, got {self.backend!r}")
        check(self.frame >= -1, f"frame must be >= 0 or -1 (middle), got {self.frame}")
        check(self.search_frames >= 0, f"search_frames must be >= 0, got {self.search_frames}")
        super().__post_init__()  # the colour model's checks


def run(p: PointParams, inputs) -> Artefact:
    ep = inputs["episode"]
    cam, frames = frames_of(ep, p.camera)
    kind = log_kind(ep)
    T, H, W = frames.shape[:3]
    frame = T // 2 if p.frame == -1 else min(p.frame, T - 1)
    loc = get_pointer(p.backend)(backend_view(p)).locate(frames, frame, kind)
    return POINT.artefact({}, {
        "frame": int(loc.frame), "camera": cam,
        "x_px": float(loc.x_px) + PIXEL_CENTRE, "y_px": float(loc.y_px) + PIXEL_CENTRE,  # pixel centre i + 0.5
        "backend": p.backend, "prompt": loc.prompt, "kind": kind, "width": int(W), "height": int(H),
        "n_frames": int(T), "note": loc.note, "appearance": loc.appearance,
    })


STAGE = STAGES.add(Stage("point", 1, PointParams, POINT, run, doc=__doc__.splitlines()[0],
                         resources=lambda p: {"GPU": 1} if p["backend"] == "molmo" else {}))  # Dask worker resource
