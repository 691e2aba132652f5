"""The effector's colour model and a per-frame locator: the gripper's marker or the hand, by colour.

``EffectorColours`` holds what the colour detector (``colour.py``) reads to find the effector: the
play marker's and the hand's colour models and the smallest blob accepted. The ``point`` stage's
colour pointer reads it from ``[stages.point]`` (``PointParams`` has the same fields, flat in
TOML), and so do the embedders that look for the effector (``pipeline.embedding.objects``,
``layout``): the runner hands them the same ``[stages.point]`` values
(``EmbedParams.effector``, ``FROM_STAGES``), so that one colour model, configured once, finds the
effector in both. ``PointParams.hand_offset_px`` is not here: it is the point stage's keypoint
calibration (face centre -> palm-top ground truth), which reaches ``track``/``touch`` through the
point artefact; the embedders centre their windows on the located face, as they always have.
"""
from __future__ import annotations

import dataclasses
from dataclasses import dataclass
from typing import Any, Literal

import numpy as np

from pipeline.config import check
from pipeline.tracking.colour import blob_centre, weights
from pipeline.tracking.fill import fill_lost


@dataclass(frozen=True)
class EffectorColours:
    # albedos in [0, 1] RGB, copied from sim/appearance.py (GRIPPER_MARKER_RGBA, HAND_SKIN_RGBA)
    play_rgb: tuple[float, float, float] = (1.0, 0.45, 0.0)
    hand_rgb: tuple[float, float, float] = (0.90, 0.70, 0.55)
    play_model: Literal["hue", "gain"] = "hue"  # small saturated marker: hue survives JPEG chroma blur
    hand_model: Literal["hue", "gain"] = "gain"  # pale, over-exposed skin: albedo x lighting gain, clipped
    play_hue_tol_deg: float = 14.0  # hue model: hue distance at which similarity reaches 0
    play_min_sat: float = 0.4  # hue model: saturation floor (skin, greys, wood fall below)
    play_min_value: float = 0.5  # hue model: brightness floor (OOD's dim brown checker falls below)
    play_tol: float = 0.12  # gain model: RGB distance ([0, 1] units) at which similarity reaches 0
    hand_tol: float = 0.15
    play_gain: tuple[float, float] = (0.3, 2.5)  # lighting gains allowed (orange is unique in the sim)
    hand_gain: tuple[float, float] = (0.7, 1.5)  # narrow: dim wood (OOD checker) and white surfaces stay out
    hand_centre: Literal["bright", "flat", "core", "centroid"] = "bright"  # hand: its lit face (back of the palm)
    flat_tol: float = 0.06  # bright: luma fraction below the top still in the face; flat: RGB distance
    play_min_area_px: int = 3  # smallest marker blob accepted (the sim's marker: ~12 px at 128 px)
    hand_min_area_px: int = 40  # smallest hand blob accepted (~250 px at 128 px; edge blends are smaller)

    def __post_init__(self):
        check(0 < self.flat_tol <= 1, f"flat_tol must be in (0, 1], got {self.flat_tol}")
        for name in ("play_tol", "hand_tol"):
            check(0 < getattr(self, name) <= 1, f"{name} must be in (0, 1], got {getattr(self, name)}")
        check(self.play_min_area_px >= 1 and self.hand_min_area_px >= 1,
              f"play_min_area_px/hand_min_area_px must be >= 1, got {self.play_min_area_px}, {self.hand_min_area_px}")
        check(0 < self.play_hue_tol_deg <= 180, f"play_hue_tol_deg must be in (0, 180], got {self.play_hue_tol_deg}")
        check(0 <= self.play_min_sat < 1 and 0 <= self.play_min_value < 1,
              f"play_min_sat/play_min_value must be in [0, 1), got {self.play_min_sat}, {self.play_min_value}")
        for name in ("play_gain", "hand_gain"):
            v = getattr(self, name)
            check(0 < v[0] <= v[1], f"{name} must be (low, high) with 0 < low <= high, got {v}")
        for name in ("play_rgb", "hand_rgb"):
            v = getattr(self, name)
            check(all(0 <= c <= 1 for c in v), f"{name} must be RGB in [0, 1], got {v}")

    @classmethod
    def of(cls, p: Any) -> "EffectorColours":
        """The colour model of any params object with these fields (e.g. ``PointParams``)."""
        return cls(**{name: getattr(p, name) for name in FIELDS})

    def appearance(self, kind: str) -> dict:
        """The colour detector's model (``colour.weights``) of a ``kind`` log's effector, JSON-able."""
        if kind == "play":
            return {"model": self.play_model, "rgb": list(self.play_rgb), "tol": self.play_tol,
                    "gain": list(self.play_gain), "hue_tol_deg": self.play_hue_tol_deg, "min_sat": self.play_min_sat,
                    "min_value": self.play_min_value, "centre": "centroid", "flat_tol": self.flat_tol}
        return {"model": self.hand_model, "rgb": list(self.hand_rgb), "tol": self.hand_tol, "gain": list(self.hand_gain),
                "hue_tol_deg": self.play_hue_tol_deg, "min_sat": self.play_min_sat, "min_value": self.play_min_value,
                "centre": self.hand_centre, "flat_tol": self.flat_tol}

    def min_area_px(self, kind: str) -> int:
        return self.play_min_area_px if kind == "play" else self.hand_min_area_px


FIELDS = tuple(f.name for f in dataclasses.fields(EffectorColours))


def locate_effector(frames: np.ndarray, kind: str, colours: EffectorColours) -> tuple[np.ndarray, list[np.ndarray]]:
    """Per frame, the effector's blob centre. ``frames`` (T, H, W, 3) uint8 -> (T, 2) float64 px (NaN
    where it is not found) and per frame the (H, W) bool mask of pixels of its colour."""
    app = colours.appearance(kind)
    min_area = colours.min_area_px(kind)
    xy = np.full((len(frames), 2), np.nan)  # (T, 2) px
    masks = []
    for t, f in enumerate(frames):
        w = weights(f, app)  # (H, W) colour similarity to the effector
        found = blob_centre(w, app["centre"], min_area_px=min_area, frame=f, flat_tol=app["flat_tol"])
        if found is not None:
            xy[t] = found[:2]
        masks.append(w > 0)
    return xy, masks


def filled(xy: np.ndarray) -> np.ndarray | None:
    """``locate_effector``'s (T, 2) px with the frames where it was not found interpolated
    (``fill.fill_lost``, float32), or None where it was found in no frame."""
    ok = np.isfinite(xy).all(axis=1)
    return fill_lost(xy, ok) if ok.any() else None
