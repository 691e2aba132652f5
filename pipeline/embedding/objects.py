"""``objects`` embedder (offline default): the object colours around the effector, effector masked.

A sim-friendly, weight-free stand-in for HAND's object-centric DINOv2 filter. Per frame:

1. **Find the effector** with the colour pointer's detector (``pipeline.tracking.colour``: the
   orange marker in play logs, the skin-coloured hand in hand logs); frames where it is not found
   are interpolated (``pipeline.tracking.fill``), the image centre if it is never found.
2. **Mask the effector out**: its colour blob (dilated by ``MASK_DILATE_PX``) and, in hand logs,
   every bluish region touching it (the sleeve). The robot's dark arm and grippers and every grey
   surface fall below the saturation floor of step 3, so neither agent's body is described.
3. **Describe what remains** as a colour histogram: saturated pixels in ``N_HUE`` hue bins x 2
   brightness levels, plus one bin for white (``D = 2 N_HUE + 1``), each pixel weighted by a
   Gaussian around the effector, at ``objects_sigmas_px`` (scaled with the image: the values are for
   128 px); each scale's histogram is L2-normalised. Object colours near the gripper/hand, not
   where they sit in the image, so that a camera shift moves it less than a whole-frame layout.
4. Append the effector's image position (x / W, y / H) x ``objects_effector_weight``: where the task
   happens (a weak cue, it moves with the camera).

D = len(objects_sigmas_px) * (2 N_HUE + 1) + 2. Only images are read (never /sim/ ground truth).

Measured (``hand report retrieval``, 3 simulated datasets of 40 play logs, seeds 0/1/2): HAND's
relevant of top 25 on the standard demos 14.4 / 14.2 / 14.2 (``layout``: 10.4 / 13.4 / 12.8; HAND
without the filter: 12.0 / 15.4 / 14.6). In this sim the first-frame half of C_visual ranks at
chance for every backend (AUC 0.49: hand demos start at a rest pose, play segments wherever the
previous primitive ended); the last frame carries the signal (AUC 0.77-0.80 here). At 30 degrees
of camera shift HAND keeps 9.8 of 25 on average (``layout``: 10.6).

Real footage: the histogram is a reasonable "what is the gripper next to" cue when objects have
distinct, saturated colours and the effector is found (a coloured marker, or the skin model);
grey/black objects, clutter of similar colours and a gripper without marker defeat it. It knows
nothing of shape or texture: for real footage use ``dinov2``.
"""
from __future__ import annotations

import cv2
import numpy as np

from pipeline.embedding import EMBEDDERS
from pipeline.tracking.effector import filled, locate_effector

N_HUE = 18  # hue bins of 20 degrees
MIN_SAT, MIN_VALUE = 0.35, 0.25  # saturated pixels: object colours (greys, dark arm, table fall below)
VALUE_SPLIT = 0.65  # two brightness levels per hue (a red block vs the dark-red burner)
WHITE_MAX_SAT, WHITE_MIN_VALUE = 0.18, 0.78  # the white bin (microwave, knob)
SLEEVE_HUE_BINS = (10, 12)  # hand logs: bluish hue bins [200, 260) deg touching the hand are masked
MASK_DILATE_PX = 2  # the effector's blob grows by this much before masking (JPEG-blurred edges)
# the effector's blob: pieces of its colour mask within this radius of its centre (px at 128 px);
# farther look-alike pixels (JPEG edges of yellow or white objects match the skin model) stay
REACH_PX = {"play": 6.0, "hand": 14.0}
REF_SIZE_PX = 128  # sigmas_px are for this image width


def colour_bins(frame: np.ndarray) -> np.ndarray:
    """(H, W, 3) uint8 RGB -> (H, W) int16 histogram bin per pixel, -1 = not an object colour."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV_FULL).astype(np.float32)  # H in [0, 256) for 360 deg
    hue = np.floor(hsv[..., 0] * (N_HUE / 256.0)).astype(np.int16) % N_HUE
    sat, val = hsv[..., 1] / 255.0, hsv[..., 2] / 255.0
    idx = np.where((sat >= MIN_SAT) & (val >= MIN_VALUE), hue * 2 + (val >= VALUE_SPLIT), -1)
    idx = np.where((sat < WHITE_MAX_SAT) & (val >= WHITE_MIN_VALUE), 2 * N_HUE, idx)
    return idx.astype(np.int16)


def merge_brightness(h: np.ndarray) -> np.ndarray:
    """(N, 2 N_HUE + 1) ``colour_bins`` histograms -> (N, N_HUE + 1): each hue's two brightness levels
    summed, white kept (a new scene's light moves an object across ``VALUE_SPLIT``)."""
    return np.concatenate([h[:, 0:2 * N_HUE:2] + h[:, 1:2 * N_HUE:2], h[:, 2 * N_HUE:]], axis=1)


def near_pieces(mask: np.ndarray, xy: np.ndarray, radius_px: float) -> np.ndarray:
    """(H, W) bool: the connected pieces of ``mask`` with a pixel within ``radius_px`` of ``xy``."""
    n, lab = cv2.connectedComponents(mask.astype(np.uint8), connectivity=8)
    if n <= 1:
        return np.zeros(mask.shape, bool)
    disc = np.zeros(mask.shape, np.uint8)
    cv2.circle(disc, (int(round(float(xy[0]))), int(round(float(xy[1])))), int(np.ceil(radius_px)), 1, -1)
    hit = np.unique(lab[(disc > 0) & mask])
    return np.isin(lab, hit[hit > 0])


def effector_mask(idx: np.ndarray, blob: np.ndarray, kind: str) -> np.ndarray:
    """(H, W) bool: the effector's colour blob, dilated, plus (hand) the bluish regions touching it."""
    k = 2 * MASK_DILATE_PX + 1
    mask = cv2.dilate(blob.astype(np.uint8), np.ones((k, k), np.uint8)) > 0
    if kind == "hand":
        lo, hi = SLEEVE_HUE_BINS
        blue = (idx >= 0) & (idx < 2 * N_HUE) & (idx // 2 >= lo) & (idx // 2 <= hi)
        _, lab = cv2.connectedComponents(blue.astype(np.uint8))
        touching = np.unique(lab[mask & blue])
        mask |= np.isin(lab, touching[touching > 0])
    return mask


def window_histogram(idx: np.ndarray, d2_px2: np.ndarray, sigma_px: float, nearest: bool = False) -> np.ndarray:
    """(D,) L2-normalised colour histogram of a bin map (``colour_bins``; -1 = no object colour),
    each pixel weighted by a Gaussian of ``sigma_px`` over its squared distance ``d2_px2`` (H, W)
    from the window's centre. D = 2 N_HUE + 1.

    The norm gets 1e-6 added, so a window with almost no object colour in it comes out near zero.
    ``nearest``: normalise by the norm alone, so that such a window describes the object colour
    nearest its centre (the Gaussian's tail, in float64), zero only when the image has none."""
    keep = idx >= 0
    g = np.exp(-d2_px2 / (2.0 * sigma_px ** 2))
    h = np.bincount(idx[keep], g[keep], minlength=2 * N_HUE + 1)  # (D,) weighted colour mass
    n = np.linalg.norm(h)
    return h / n if nearest and n > 0 else h / (n + 1e-6)


class ObjectsEmbedder:
    pooling = "effector-window colour histogram"  # Gaussian-weighted around the effector, per scale

    def __init__(self, p):
        self.sigmas_px = tuple(float(s) for s in p.objects_sigmas_px)
        self.effector_weight = float(p.objects_effector_weight)
        self.dim = len(self.sigmas_px) * (2 * N_HUE + 1) + 2
        self.colours = p.effector  # the effector's colour model: [stages.point]'s (EmbedParams.effector)

    def locate(self, frames: np.ndarray, kind: str) -> tuple[np.ndarray, list[np.ndarray]]:
        """-> (T, 2) effector px (filled), per-frame (H, W) bool colour blob of the effector."""
        T, H, W = frames.shape[:3]
        xy, masks = locate_effector(frames, kind, self.colours)
        xy = filled(xy)
        if xy is None:
            xy = np.tile(np.float32([W / 2, H / 2]), (T, 1))
        reach = REACH_PX[kind] * W / REF_SIZE_PX
        return xy.astype(np.float32), [near_pieces(b, xy[t], reach) for t, b in enumerate(masks)]

    def embed(self, frames: np.ndarray, kind: str = "play") -> np.ndarray:
        T, H, W = frames.shape[:3]
        xy, blobs = self.locate(frames, kind)
        yy, xx = np.mgrid[0:H, 0:W]  # (H, W) px
        scale = W / REF_SIZE_PX
        out = np.empty((T, self.dim), np.float32)  # (T, D)
        for t, f in enumerate(frames):
            idx = colour_bins(f)
            idx[effector_mask(idx, blobs[t], kind)] = -1
            d2 = (xx - xy[t, 0]) ** 2 + (yy - xy[t, 1]) ** 2  # (H, W) px^2 from the effector
            parts = [window_histogram(idx, d2, s * scale) for s in self.sigmas_px]
            parts.append(self.effector_weight * xy[t] / np.array([W, H]))
            out[t] = np.concatenate(parts)
        return out


EMBEDDERS.add("objects", ObjectsEmbedder)


def touched_histograms(frames: np.ndarray, xy_px: np.ndarray, starts: np.ndarray, contacts: np.ndarray,
                       sigma_px: float, offset_px: tuple[float, float] = (0.0, 0.0),
                       nearest: bool = False) -> np.ndarray:
    """The colours of what each sub-trajectory's effector went to, read before it got there.

    ``frames`` (T, H, W, 3) uint8, ``xy_px`` (T, 2) the effector's track, ``starts`` / ``contacts``
    (S,) each sub-trajectory's first and contact frame -> (S, 2 N_HUE + 1) float32: the colour
    histogram (``colour_bins``) of the sub-trajectory's FIRST frame in a Gaussian window of
    ``sigma_px`` (at 128 px) around where the effector is at its contact frame, moved by
    ``offset_px`` (dx, dy at 128 px: from the tracked point to where the effector touches), L2-normalised
    (``nearest``: see ``window_histogram``).
    At the contact frame the gripper or hand covers the object; in the first frame it is elsewhere,
    so the object shows. Nothing is masked: an effector still over the spot is described too.
    """
    T, H, W = frames.shape[:3]
    yy, xx = np.mgrid[0:H, 0:W]  # (H, W) px
    s = sigma_px * W / REF_SIZE_PX
    dx, dy = (float(v) * W / REF_SIZE_PX for v in offset_px)
    out = np.zeros((len(starts), 2 * N_HUE + 1), np.float32)
    bins = {}
    for i, (a, c) in enumerate(zip(starts, contacts)):
        if int(a) not in bins:
            bins[int(a)] = colour_bins(frames[int(a)])
        d2 = (xx - xy_px[int(c), 0] - dx) ** 2 + (yy - xy_px[int(c), 1] - dy) ** 2  # (H, W) px^2 from the touch point
        out[i] = window_histogram(bins[int(a)], d2, s, nearest)
    return out
