"""Stage ``track``: two-way point track from the query frame (forward to the end, backward to 0).

Output: per-frame (x, y) px and the tracker's visibility. Lost frames (visible=False) are filled
by ``pipeline.tracking.fill`` (linear in time, ends held) so downstream paths have no gaps.
Backends: ``lk`` (OpenCV pyramidal LK + forward-backward check + colour/template snap +
re-acquisition; offline default), ``cotracker3`` (local checkpoint, CUDA when present, CC-BY-NC).
"""
from __future__ import annotations

from dataclasses import dataclass
from typing import ClassVar, Literal

import numpy as np

from pipeline.config import check
from pipeline.params import backend_view
from pipeline.errors import StageError
from pipeline.stage import STAGES, Stage
from pipeline.stages._frames import frames_of, log_kind
from pipeline.tracking import PIXEL_CENTRE, TRACKER_MODULES, get_tracker
from pipeline.tracking.fill import FILL_DOC, fill_lost
from schemas.artefact import Artefact
from schemas.layouts import TRACK


@dataclass(frozen=True)
class TrackParams:
    backend: str = "lk"  # lk | cotracker3
    # lk: pyramidal Lucas-Kanade
    win_px: int = 9  # LK window side, px (odd)
    levels: int = 2  # pyramid levels above the full image
    fb_max_px: float = 1.0  # forward-backward round-trip error above which an LK step is rejected
    snap: Literal["colour", "template", "none"] = "colour"  # appearance correction, see lk.py
    snap_radius_px: float = 12.0  # search radius around the prediction (5 Hz steps move several px)
    reacquire_growth_px: float = 16.0  # extra search radius per lost frame (re-acquisition), ~ 2 fast 5 Hz steps
    # colour snap: the colour model comes from the point artefact (colour pointer); for other pointers
    # it is sampled at the query pixel, with these settings
    colour_tol: float = 0.12  # RGB distance ([0, 1] units) at which similarity reaches 0
    colour_gain: tuple[float, float] = (0.6, 1.6)  # lighting gains allowed around the sampled colour
    hand_centre: Literal["bright", "flat", "core", "centroid"] = "bright"  # hand: its lit face (back of the palm)
    flat_tol: float = 0.06  # bright: luma fraction below the top still in the face; flat: RGB distance
    play_min_area_frac: float = 0.25  # colour snap: blobs smaller than this x the query blob are "lost"
    hand_min_area_frac: float = 0.4  # (hand: higher, so look-alike fragments -- button rims -- stay out)
    template_px: int = 4  # template snap: patch half-size, px
    template_min_score: float = 0.6  # template snap: lowest normalised cross-correlation accepted
    # cotracker3: local clone (with hubconf.py) and checkpoint (scaled_offline.pth); CC-BY-NC-4.0
    cotracker_src: str = ""
    cotracker_ckpt: str = ""

    # Which backend owns which field (pipeline/params.py): only the selected backend's enter the run key.
    BACKEND_FIELDS: ClassVar[dict[str, tuple[str, ...]]] = {
        "lk": ("win_px", "levels", "fb_max_px", "snap", "snap_radius_px", "reacquire_growth_px", "colour_tol",
               "colour_gain", "hand_centre", "flat_tol", "play_min_area_frac", "hand_min_area_frac", "template_px",
               "template_min_score"),
        "cotracker3": ("cotracker_src", "cotracker_ckpt"),
    }
    WEIGHT_FIELDS: ClassVar[tuple[str, ...]] = ("cotracker_src", "cotracker_ckpt")  # by content, not path

    def __post_init__(self):
        check(self.backend in TRACKER_MODULES, f"backend must be one of {sorted(TRACKER_MODULES)}, got {self.backend!r}")
        check(self.win_px >= 3 and self.win_px % 2 == 1, f"win_px must be odd and >= 3, got {self.win_px}")
        check(0 <= self.levels <= 6, f"levels must be in [0, 6], got {self.levels}")
        check(self.fb_max_px > 0, f"fb_max_px must be > 0, got {self.fb_max_px}")
        check(self.snap_radius_px > 0, f"snap_radius_px must be > 0, got {self.snap_radius_px}")
        check(self.reacquire_growth_px >= 0, f"reacquire_growth_px must be >= 0, got {self.reacquire_growth_px}")
        check(0 < self.flat_tol <= 1, f"flat_tol must be in (0, 1], got {self.flat_tol}")
        check(0 < self.colour_tol <= 1, f"colour_tol must be in (0, 1], got {self.colour_tol}")
        check(0 < self.colour_gain[0] <= self.colour_gain[1], f"colour_gain must be (low, high), 0 < low <= high, got {self.colour_gain}")
        for name in ("play_min_area_frac", "hand_min_area_frac"):
            check(0 <= getattr(self, name) <= 1, f"{name} must be in [0, 1], got {getattr(self, name)}")
        check(self.template_px >= 1, f"template_px must be >= 1, got {self.template_px}")
        check(-1 <= self.template_min_score <= 1, f"template_min_score must be in [-1, 1], got {self.template_min_score}")


def run(p: TrackParams, inputs) -> Artefact:
    ep, pt = inputs["episode"], inputs["point"]
    cam, frames = frames_of(ep, pt.meta.get("camera", ""))
    kind = log_kind(ep)
    T, H, W = frames.shape[:3]
    q = int(pt.meta["frame"])
    xy0 = np.array([pt.meta["x_px"], pt.meta["y_px"]], np.float64)  # pixel centre i + 0.5
    if not (0 <= q < T) or not (0 <= xy0[0] <= W and 0 <= xy0[1] <= H):
        raise StageError(f"query point (frame {q}, x {xy0[0]:.1f}, y {xy0[1]:.1f}) is outside the "
                         f"{T}-frame {W}x{H} episode. Fix: re-run the point stage for this log")
    xy, vis = get_tracker(p.backend)(backend_view(p)).track(frames, q, xy0 - PIXEL_CENTRE, kind,
                                              pt.meta.get("appearance"))  # backends: centre at i
    xy = xy + PIXEL_CENTRE
    vis = np.asarray(vis, bool) & np.isfinite(xy).all(axis=1)
    filled = fill_lost(xy, vis)  # (T, 2) px
    return TRACK.artefact({"xy_px": filled, "visible": vis}, {
        "camera": cam, "width": int(W), "height": int(H), "query_frame": q, "backend": p.backend,
        "fill": FILL_DOC, "kind": kind, "n_lost": int((~vis).sum()), "log_id": ep.meta.get("log_id"),
    })


STAGE = STAGES.add(Stage("track", 1, TrackParams, TRACK, run, doc=__doc__.splitlines()[0],
                         resources=lambda p: {"GPU": 1} if p["backend"] == "cotracker3" else {}))  # Dask worker resource
