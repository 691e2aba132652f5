"""The two cameras, their shift for robustness probes, and pinhole projection into pixels.

Pixel convention (``project``): x to the right, y down, in pixels of the rendered image, with
pixel (col, row) covering [col, col+1) x [row, row+1): pixel centres sit at integer + 0.5.
A camera shift orbits the camera about its look-at point: ``yaw`` around the vertical axis
(positive = counter-clockwise seen from above), ``pitch`` in elevation (positive = higher).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from pipeline.errors import ConfigError


@dataclass(frozen=True)
class CameraSpec:
    name: str
    pos: tuple[float, float, float]
    target: tuple[float, float, float]
    fovy_deg: float


CAMERA_SPECS = {
    "external": CameraSpec("external", (0.80, 0.62, 0.62), (0.02, 0.32, 0.03), 50.0),
    "over_shoulder": CameraSpec("over_shoulder", (0.34, -0.16, 0.74), (-0.03, 0.38, 0.0), 56.0),
}
CAMERAS = tuple(CAMERA_SPECS)  # ("external", "over_shoulder"); the first is the tracking camera


def shifted_pos(spec: CameraSpec, shift_deg: float, axis: str) -> np.ndarray:
    pos, tgt = np.asarray(spec.pos, float), np.asarray(spec.target, float)
    v = pos - tgt
    a = np.deg2rad(shift_deg)
    if axis == "yaw":
        c, s = np.cos(a), np.sin(a)
        v = np.array([c * v[0] - s * v[1], s * v[0] + c * v[1], v[2]])
    elif axis == "pitch":
        r = np.linalg.norm(v)
        horiz = np.hypot(v[0], v[1])
        elev = np.arctan2(v[2], horiz) + a
        if not 0.0 < elev < np.deg2rad(89.0):
            raise ConfigError(f"pitch shift {shift_deg} deg puts camera {spec.name} at elevation "
                              f"{np.rad2deg(elev):.1f} deg. Fix: use a shift that keeps it in (0, 89) deg")
        u = v[:2] / horiz
        v = np.array([u[0] * r * np.cos(elev), u[1] * r * np.cos(elev), r * np.sin(elev)])
    else:
        raise ConfigError(f"axis must be 'yaw' or 'pitch', got {axis!r}")
    return tgt + v


def look_at_xyaxes(pos: np.ndarray, target: np.ndarray) -> np.ndarray:
    """(6,) MuJoCo ``xyaxes`` of a camera at ``pos`` looking at ``target`` with world z up."""
    f = (target - pos) / np.linalg.norm(target - pos)
    x = np.cross(f, [0.0, 0.0, 1.0])
    x /= np.linalg.norm(x)
    y = np.cross(-f, x)
    return np.concatenate([x, y])


def camera_xml(name: str, shift_deg: float = 0.0, axis: str = "yaw") -> str:
    spec = CAMERA_SPECS[name]
    pos = shifted_pos(spec, shift_deg, axis)
    xy = look_at_xyaxes(pos, np.asarray(spec.target, float))
    p = " ".join(f"{v:.6f}" for v in pos)
    a = " ".join(f"{v:.6f}" for v in xy)
    return f'<camera name="{name}" pos="{p}" xyaxes="{a}" fovy="{spec.fovy_deg:g}"/>'


def project(cam_pos: np.ndarray, cam_mat: np.ndarray, fovy_deg: float, width: int, height: int,
            points: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """World points (N, 3) m -> pixels (N, 2) and in_front (N,) bool. ``cam_mat`` is (3, 3), columns
    the camera's x, y, z axes in world (MuJoCo ``cam_xmat``); the camera looks along -z."""
    pc = (np.asarray(points, float) - cam_pos) @ cam_mat  # (N, 3) camera frame
    depth = -pc[:, 2]
    f = 0.5 * height / np.tan(np.deg2rad(fovy_deg) / 2)  # focal length, px
    with np.errstate(divide="ignore", invalid="ignore"):
        x = 0.5 * width + f * pc[:, 0] / depth
        y = 0.5 * height - f * pc[:, 1] / depth
    return np.stack([x, y], 1), depth > 1e-6
