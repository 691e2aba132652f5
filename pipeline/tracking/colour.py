"""Colour models and blob location, shared by the ``colour`` pointer and the ``lk`` tracker's snap.

A pixel's similarity to a target is either ``hue`` (a hue window plus saturation and brightness
floors: survives shading and JPEG's blurred 4:2:0 chroma; for a small saturated marker) or
``gain`` (the albedo under a bounded lighting gain, clipped at white: for a large, pale, partly
over-exposed surface such as the sim's hand). An appearance dict (``APPEARANCE_KEYS``) carries
the model from the pointer to the tracker. ``blob_centre`` picks a blob and locates it: centroid
(a sphere), ``bright`` (the middle of its lit face, the back of a palm), ``flat``, ``core``.
"""
from __future__ import annotations

from typing import Literal

import cv2
import numpy as np


Centre = Literal["centroid", "core", "flat", "bright"]


APPEARANCE_KEYS = ("model", "rgb", "tol", "gain", "hue_tol_deg", "min_sat", "min_value", "centre", "flat_tol")


def weights(frame: np.ndarray, app: dict) -> np.ndarray:
    """(H, W) float32 in [0, 1] colour similarity under the appearance dict ``app``."""
    if app["model"] == "hue":
        return hue_similarity(frame, app["rgb"], app["hue_tol_deg"], app["min_sat"], app["min_value"])
    return similarity(frame, app["rgb"], app["tol"], app["gain"])


def hue_similarity(frame: np.ndarray, rgb: tuple[float, float, float], hue_tol_deg: float, min_sat: float,
                   min_value: float) -> np.ndarray:
    """(H, W) float32: 1 - |hue - target hue| / tol where saturation >= ``min_sat`` and value
    (max channel) >= ``min_value``, else 0. Hue survives shading and JPEG's 4:2:0 chroma."""
    hsv = cv2.cvtColor(frame, cv2.COLOR_RGB2HSV_FULL).astype(np.float32)  # H in [0, 256) for 360 deg
    target = cv2.cvtColor(np.uint8([[np.clip(np.asarray(rgb) * 255, 0, 255)]]), cv2.COLOR_RGB2HSV_FULL)[0, 0]
    dh = np.abs(hsv[..., 0] - float(target[0])) * (360.0 / 256.0)
    dh = np.minimum(dh, 360.0 - dh)  # (H, W) deg, circular
    w = np.clip(1.0 - dh / hue_tol_deg, 0.0, 1.0)
    w[(hsv[..., 1] < min_sat * 255) | (hsv[..., 2] < min_value * 255)] = 0.0
    return w.astype(np.float32)


def similarity(frame: np.ndarray, rgb: tuple[float, float, float], tol: float,
               gain: tuple[float, float] = (0.5, 2.0), n_gain: int = 16) -> np.ndarray:
    """(H, W) float32 in [0, 1]: how well each pixel fits the target colour under some lighting.

    Shading model: a lit surface of albedo ``rgb`` renders as clip(k * rgb, 0, 1) for a gain k in
    ``gain`` (the renderer and cameras clip at white, which bends the hue of bright faces). The
    distance is min over k of the Euclidean RGB distance in [0, 1] units; similarity falls linearly
    from 1 (exact) to 0 at ``tol``. Bounding k keeps dark look-alikes (wood under dim light, k
    small) and white surfaces (any albedo at large k) out.
    """
    img = frame.astype(np.float32) / 255.0  # (H, W, 3) in [0, 1]
    ks = np.geomspace(gain[0], gain[1], n_gain).astype(np.float32)  # (K,)
    model = np.clip(ks[:, None] * np.asarray(rgb, np.float32)[None, :], 0.0, 1.0)  # (K, 3) rendered colours
    d2 = ((img[:, :, None, :] - model[None, None]) ** 2).sum(axis=3)  # (H, W, K)
    d = np.sqrt(d2.min(axis=2))  # (H, W)
    return np.clip(1.0 - d / tol, 0.0, 1.0).astype(np.float32)


def _face_centre(frame: np.ndarray, comp: np.ndarray, mode: str, tol: float, area: int) -> tuple[float, float, int]:
    """The centre of the blob's main face: ``flat`` = pixels within ``tol`` of the commonest colour,
    ``bright`` = pixels with luma >= (1 - ``tol``) x the blob's 95th-percentile luma."""
    if mode == "bright":
        luma = cv2.cvtColor(frame, cv2.COLOR_RGB2GRAY).astype(np.float32)  # full resolution even in JPEG
        near = comp & (luma >= (1.0 - tol) * np.percentile(luma[comp], 95))
    else:
        pix = frame[comp].astype(np.float32) / 255.0  # (n, 3)
        q = (pix * 32).astype(np.int32)  # (n, 3) colour bins 1/32 wide
        bins, inv, counts = np.unique(q, axis=0, return_inverse=True, return_counts=True)
        mode_rgb = np.median(pix[inv.reshape(-1) == int(np.argmax(counts))], axis=0)  # (3,) the commonest colour
        near = np.zeros(comp.shape, bool)
        near[comp] = (np.linalg.norm(pix - mode_rgb, axis=1) < tol) | (q == bins[np.argmax(counts)]).all(axis=1)
    # the largest piece after an opening (thin stripes of the same colour -- finger tops -- go),
    # then grown back into the unopened face pixels it touches (thin slivers beside the sleeve)
    opened = cv2.morphologyEx(near.astype(np.uint8), cv2.MORPH_OPEN, np.ones((3, 3), np.uint8))
    src = opened if opened.any() else near.astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(src, connectivity=4)
    region = (labels == 1 + int(np.argmax(stats[1:, cv2.CC_STAT_AREA]))).astype(np.uint8)
    for _ in range(2):
        region = cv2.dilate(region, np.ones((3, 3), np.uint8)) & near.astype(np.uint8)
    ys, xs = np.nonzero(region)
    hull = cv2.convexHull(np.stack([xs, ys], 1).astype(np.int32))
    (cx, cy), _, _ = cv2.minAreaRect(hull)  # the face's extent: unbiased by bites and uneven edges
    return float(cx), float(cy), area


def _fill_holes(mask: np.ndarray) -> np.ndarray:
    """(H, W) bool -> the same with enclosed holes filled (flood fill from the border)."""
    h, w = mask.shape
    pad = np.zeros((h + 2, w + 2), np.uint8)
    pad[1:-1, 1:-1] = mask
    outside = pad.copy()
    cv2.floodFill(outside, np.zeros((h + 4, w + 4), np.uint8), (0, 0), 1)
    return (mask | (outside[1:-1, 1:-1] == 0)).astype(bool)


def blob_centre(
    w: np.ndarray,
    mode: Centre = "centroid",
    near: tuple[float, float] | None = None,
    radius_px: float | None = None,
    min_area_px: int = 3,
    frame: np.ndarray | None = None,
    flat_tol: float = 0.04,
    select: Literal["nearest", "largest"] = "nearest",
) -> tuple[float, float, int] | None:
    """Centre (x_px, y_px, area_px) of one blob of ``w > 0``, or None when there is none.

    The blob is the largest one, or (with ``near``) the one with a pixel closest to ``near`` (or with
    ``select="largest"`` the largest of those) at most ``radius_px`` away; the whole blob is used,
    even where it extends past that radius.
    ``centroid``: similarity-weighted mean of the blob (a sphere's centre). ``core``: mean of the
    pixels whose distance to the blob edge is >= 70% of the maximum, i.e. the thickest part (a palm,
    not the fingers or the wrist). ``flat`` (needs ``frame``): the centroid of the blob's largest
    region of one uniform colour (within ``flat_tol`` of the blob's most common colour), i.e. its
    largest flat face -- in the sim the back of the palm, a box face, while fingers and thumb are
    curved capsules -- located as the centre of the minimum-area rectangle around it, which holes (a
    rendered site) and bites (the sleeve covering the back of the palm) do not move. ``bright``: the same with the blob's brightest
    pixels (luma within ``flat_tol`` of its top) as the face -- the lit back of the palm, which stays
    apart from the fingers and the shaded front face even in JPEG. ``area_px`` is the whole blob's.
    """
    mask = (w > 0).astype(np.uint8)
    n, labels, stats, _ = cv2.connectedComponentsWithStats(mask, connectivity=8)
    if n <= 1:
        return None
    areas = stats[1:, cv2.CC_STAT_AREA]
    ok = np.flatnonzero(areas >= min_area_px) + 1  # component labels that are big enough
    if ok.size == 0:
        return None
    if near is None:
        lab = int(ok[np.argmax(stats[ok, cv2.CC_STAT_AREA])])
    else:
        ys, xs = np.nonzero(labels)
        dmin = np.full(n, np.inf)  # (n,) closest pixel of each component to ``near``
        np.minimum.at(dmin, labels[ys, xs], np.hypot(xs - near[0], ys - near[1]))
        keep = np.full(n, np.inf)
        keep[ok] = dmin[ok]
        if radius_px is not None:
            keep[keep > radius_px] = np.inf
        if not np.isfinite(keep).any():
            return None
        if select == "largest":
            cand = np.flatnonzero(np.isfinite(keep))
            lab = int(cand[np.argmax(stats[cand, cv2.CC_STAT_AREA])])
        else:
            lab = int(np.argmin(keep))
    comp = labels == lab  # (H, W) bool
    area = int(comp.sum())
    if mode in ("flat", "bright"):
        if frame is None:
            raise ValueError(f"blob_centre(mode={mode!r}) needs the frame")
        return _face_centre(frame, comp, mode, flat_tol, area)
    if mode == "core":
        dist = cv2.distanceTransform(comp.astype(np.uint8), cv2.DIST_L2, 5)
        comp = dist >= 0.7 * dist.max()
        weight = dist * comp
    else:  # holes (a specular highlight inside a marker) count fully; edge pixels by similarity
        filled = _fill_holes(comp)
        weight = np.where(filled & ~comp, 1.0, w * comp)
        comp = filled
    ys, xs = np.nonzero(comp)
    ws = weight[ys, xs].astype(np.float64)
    if ws.sum() <= 0:
        return None
    return float((xs * ws).sum() / ws.sum()), float((ys * ws).sum() / ws.sum()), area
