"""``lk`` tracker (offline default): pyramidal Lucas-Kanade, two ways from the query frame.

Per step t-1 -> t (forward; backward mirrors it):
1. LK moves the point from frame t-1 to t, then back; the step is kept only if the round trip
   lands within ``fb_max_px`` of the start (forward-backward check). Otherwise the prediction is
   the last good position extrapolated at its last velocity.
2. ``snap`` corrects the prediction on frame t against the query frame's appearance:
   ``colour``: the nearest blob matching the target colour (the colour pointer's model from the
   point artefact, else the query pixel's colour sampled at the query frame) within
   ``snap_radius_px``; its centroid (play: a marker sphere) or the middle of its thickest lit
   part (hand: the back of the palm, see ``colour.blob_centre``).
   ``template``: normalised cross-correlation with the query-frame patch, sub-pixel peak.
   ``none``: LK alone.
3. No match (occluded, out of view, a blob under ``*_min_area_frac`` of the query's) marks frame
   t lost. Re-acquisition: later frames search around the extrapolated and the last good position
   with a radius growing by ``reacquire_growth_px`` per lost frame, taking the LARGEST matching blob
   there (so a look-alike fragment does not capture the track).
Lost frames hold NaN and visible=False; the stage fills them (``pipeline.tracking.fill``).
"""
from __future__ import annotations

import cv2
import numpy as np

from pipeline.tracking import TRACKERS, TrackerError
from pipeline.tracking.colour import APPEARANCE_KEYS, blob_centre, weights


def _gray(frames: np.ndarray) -> list[np.ndarray]:
    return [cv2.cvtColor(f, cv2.COLOR_RGB2GRAY) for f in frames]  # T x (H, W) uint8


def _subpixel_peak(score: np.ndarray) -> tuple[float, float, float]:
    """Argmax of a 2-D score map with a parabola fit on each axis -> (x, y, peak)."""
    _, peak, _, (ix, iy) = cv2.minMaxLoc(score)
    dx = dy = 0.0
    if 0 < ix < score.shape[1] - 1:
        l, c, r = score[iy, ix - 1], score[iy, ix], score[iy, ix + 1]
        den = l - 2 * c + r
        dx = 0.5 * (l - r) / den if den < 0 else 0.0
    if 0 < iy < score.shape[0] - 1:
        u, c, d = score[iy - 1, ix], score[iy, ix], score[iy + 1, ix]
        den = u - 2 * c + d
        dy = 0.5 * (u - d) / den if den < 0 else 0.0
    return ix + dx, iy + dy, float(peak)


class LKTracker:
    def __init__(self, p):
        self.p = p
        self.lk = dict(winSize=(p.win_px, p.win_px), maxLevel=p.levels,
                       criteria=(cv2.TERM_CRITERIA_EPS | cv2.TERM_CRITERIA_COUNT, 30, 0.01))

    # -- one LK step with the forward-backward check ------------------------------------------
    def _lk_step(self, g0: np.ndarray, g1: np.ndarray, xy: np.ndarray) -> np.ndarray | None:
        p0 = xy.reshape(1, 1, 2).astype(np.float32)
        p1, st1, _ = cv2.calcOpticalFlowPyrLK(g0, g1, p0, None, **self.lk)
        if p1 is None or not st1[0, 0]:
            return None
        pb, st2, _ = cv2.calcOpticalFlowPyrLK(g1, g0, p1, None, **self.lk)
        if pb is None or not st2[0, 0] or np.linalg.norm(pb[0, 0] - p0[0, 0]) > self.p.fb_max_px:
            return None
        return p1[0, 0].astype(np.float64)

    # -- appearance snaps ----------------------------------------------------------------------
    def _snap_template(self, frame: np.ndarray, pred: np.ndarray, radius: float) -> np.ndarray | None:
        r, tpl = self.p.template_px, self._tpl
        H, W = frame.shape[:2]
        x0, y0 = int(round(pred[0] - radius - r)), int(round(pred[1] - radius - r))
        x1, y1 = int(round(pred[0] + radius + r)) + 1, int(round(pred[1] + radius + r)) + 1
        x0, y0, x1, y1 = max(0, x0), max(0, y0), min(W, x1), min(H, y1)
        if x1 - x0 < tpl.shape[1] or y1 - y0 < tpl.shape[0]:
            return None
        score = cv2.matchTemplate(frame[y0:y1, x0:x1], tpl, cv2.TM_CCOEFF_NORMED)  # (h', w')
        x, y, peak = _subpixel_peak(score)
        if not np.isfinite(peak) or peak < self.p.template_min_score:
            return None
        return np.array([x0 + x + r, y0 + y + r])

    def _snap_colour(self, frame: np.ndarray, pred: np.ndarray, radius: float, reacquire: bool = False) -> np.ndarray | None:
        a = self._app
        H, W = frame.shape[:2]
        m = radius + self._margin  # only a window around the prediction: the blob plus the search radius
        x0, y0 = int(max(0, pred[0] - m)), int(max(0, pred[1] - m))
        x1, y1 = int(min(W, pred[0] + m + 1)), int(min(H, pred[1] + m + 1))
        if x1 <= x0 or y1 <= y0:
            return None
        crop = frame[y0:y1, x0:x1]
        found = blob_centre(weights(crop, a), a["centre"], near=(pred[0] - x0, pred[1] - y0), radius_px=radius,
                            min_area_px=max(1, int(self._min_area_frac * self._area)),
                            frame=crop, flat_tol=a["flat_tol"], select="largest" if reacquire else "nearest")
        if found is None:
            return None
        xy = np.array([found[0] + x0, found[1] + y0]) + self._offset
        if np.hypot(*(xy - pred)) > radius:
            return None  # a blob whose centre is implausibly far (merged with a look-alike)
        return xy

    def _prepare(self, frame: np.ndarray, xy: np.ndarray, kind: str, appearance: dict | None) -> None:
        H, W = frame.shape[:2]
        x, y = int(round(xy[0])), int(round(xy[1]))
        if self.p.snap == "colour":
            if appearance and all(k in appearance for k in APPEARANCE_KEYS):  # the colour pointer's model
                self._app = dict(appearance)
            else:  # sampled: the median colour of the 3x3 pixels around the query, "gain" model
                patch = frame[max(0, y - 1):y + 2, max(0, x - 1):x + 2].reshape(-1, 3)
                self._app = {"model": "gain", "rgb": [float(c) for c in np.median(patch, axis=0) / 255.0],
                             "tol": self.p.colour_tol, "gain": list(self.p.colour_gain), "hue_tol_deg": 0.0,
                             "min_sat": 0.0, "min_value": 0.0,
                             "centre": "centroid" if kind == "play" else self.p.hand_centre, "flat_tol": self.p.flat_tol}
            a = self._app
            self._offset = np.asarray(a.get("offset_px", (0.0, 0.0)), np.float64)  # the pointer's calibration
            found = blob_centre(weights(frame, a), a["centre"], near=tuple(xy - self._offset), radius_px=2.0, min_area_px=1,
                                frame=frame, flat_tol=a["flat_tol"])
            self._area = found[2] if found else 1
            self._margin = 2.0 * np.sqrt(self._area) + 4.0  # px: about the blob's size, around the search radius
            self._min_area_frac = self.p.play_min_area_frac if kind == "play" else self.p.hand_min_area_frac
        if self.p.snap == "template" or self.p.snap == "none":
            r = self.p.template_px
            if not (r <= x < W - r and r <= y < H - r):
                x, y = min(max(x, r), W - r - 1), min(max(y, r), H - r - 1)
            self._tpl = frame[y - r:y + r + 1, x - r:x + r + 1].copy()  # (2r+1, 2r+1, 3)

    # -- the two-way track ---------------------------------------------------------------------
    def track(self, frames: np.ndarray, query_frame: int, xy_px, kind: str = "play", appearance: dict | None = None):
        T = len(frames)
        if not 0 <= query_frame < T:
            raise TrackerError(f"query frame {query_frame} outside [0, {T}). Fix: re-run the point stage")
        q_xy = np.asarray(xy_px, np.float64)
        self._prepare(frames[query_frame], q_xy, kind, appearance)
        gray = _gray(frames)
        xy = np.full((T, 2), np.nan)  # (T, 2) px, NaN where lost
        vis = np.zeros(T, bool)
        xy[query_frame], vis[query_frame] = q_xy, True
        for step in (1, -1):
            good_t, good, vel = query_frame, q_xy, np.zeros(2)
            for t in range(query_frame + step, T if step > 0 else -1, step):
                prev = t - step
                lk = self._lk_step(gray[prev], gray[t], xy[prev]) if vis[prev] else None
                n_lost = abs(t - good_t) - 1  # frames lost since the last good one
                radius = self.p.snap_radius_px + self.p.reacquire_growth_px * n_lost
                # where to look: the LK step; else the last good position moved on at its last
                # velocity, and (re-acquisition) the last good position itself
                preds = ([lk] if lk is not None else []) + [good + vel * (n_lost + 1), good]
                new = None
                for pred in preds:
                    if self.p.snap == "colour":
                        new = self._snap_colour(frames[t], pred, radius, reacquire=n_lost > 0)
                    elif self.p.snap == "template":
                        new = self._snap_template(frames[t], pred, radius)
                    else:
                        new = pred if pred is lk else self._snap_template(frames[t], pred, radius)
                    if new is not None:
                        break
                if new is None:
                    continue
                xy[t], vis[t] = new, True
                vel = (new - good) / (n_lost + 1)
                good_t, good = t, new
        return xy.astype(np.float32), vis


TRACKERS.add("lk", LKTracker)
