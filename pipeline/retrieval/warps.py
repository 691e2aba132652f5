"""View warps of a query path: a family of 2D linear maps, for retrieval across camera moves.

A camera that moved between the play data and the demo shows the same motion through a
different projection. Over the small region one sub-trajectory covers, that change is close to
a 2D linear map of the image-plane steps. Least-squares fits between the same sim demo seen
from the shifted and the unshifted camera (``experiments/diag_view_maps.py``) give mostly a horizontal
squeeze (yaw: x scale 0.14-0.9), a vertical squeeze or stretch (pitch: y scale 0.5-1.6) and a
vertical shear (y += 0.1-1.5 x), with little rotation. ``warp_family`` builds every combination
of the given x scales, y scales, vertical shears and rotations: ``methods.py`` aligns each
warped copy of a query with S-DTW and keeps, per play segment, the best cost times
``1 + penalty * strength(A)``, so that a warp must pay for itself (the identity costs nothing).

The family is generic (no camera model): rotations in degrees, scales as factors. Warps act on
the raw relative steps (N, 2), before any resampling. An empty family = the identity only (the
paper's behaviour).
"""
from __future__ import annotations

import itertools

import numpy as np


def warp_family(x_scale: tuple[float, ...], y_scale: tuple[float, ...], shear: tuple[float, ...],
                rot_deg: tuple[float, ...] = ()) -> np.ndarray:
    """(W, 2, 2) maps A = R(rot) @ [[x_scale, 0], [shear, y_scale]] (new = A @ old), identity first;
    duplicates dropped."""
    mats = [np.eye(2)]
    for sx, sy, sh, r in itertools.product(x_scale or (1.0,), y_scale or (1.0,), shear or (0.0,), rot_deg or (0.0,)):
        a = np.deg2rad(r)
        R = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
        A = R @ np.array([[sx, 0.0], [sh, sy]])
        if not any(np.allclose(A, M) for M in mats):
            mats.append(A)
    return np.stack(mats)


def strength(A: np.ndarray) -> np.ndarray:
    """(W, 2, 2) -> (W,) how far each map is from the identity: ||log of its singular values||_1
    (scale, squeeze) plus the rotation of its polar factor in units of 30 degrees; 0 for the identity."""
    A = np.asarray(A, np.float64).reshape(-1, 2, 2)
    U, sv, Vt = np.linalg.svd(A)
    R = U @ Vt  # (W, 2, 2) nearest rotation (a reflection if det < 0)
    rot = np.abs(np.arctan2(R[:, 1, 0], R[:, 0, 0])) / np.deg2rad(30.0)
    return rot + np.abs(np.log(np.maximum(sv, 1e-9))).sum(1)


def apply(query: np.ndarray, A: np.ndarray) -> np.ndarray:
    """(N, 2) steps, (2, 2) map -> (N, 2) float32 warped steps."""
    return (np.asarray(query, np.float64) @ np.asarray(A, np.float64).T).astype(np.float32)
